"""``/v1/plans/{plan_id}/flights``: a plan's flights, as the executor reported them.

``firedrop fly`` posts its post-flight report (``schemas.FlightReport``) after a flight
(docs/flying.md); the service keeps it with the plan until the plan is deleted. A report
is checked whole before anything is stored: a malformed one is a 422 naming its field,
one of a plan not stored a 404, and neither stores anything.
"""

from __future__ import annotations

import json
import uuid
from datetime import UTC, datetime
from typing import Annotated

from fastapi import APIRouter, Path, Query, Response
from fastapi.responses import JSONResponse

from schemas import FieldError, Flight, FlightPage, FlightReport, FlightSummary
from server.api.admission import require_writable
from server.api.deps import FlightPlanStore, FlightStoreDep, KeyRequired
from server.api.json_body import StrictJsonRoute
from server.api.lookup import store_call
from server.api.pages import Cursor, decode_cursor, encode_cursor
from server.core.problems import ServiceError, responses
from server.store import FlightRecord

PREFIX = "/v1/plans/{plan_id}/flights"

router = APIRouter(prefix=PREFIX, tags=["flights"], route_class=StrictJsonRoute)

PlanId = Annotated[
    str,
    Path(
        description="The plan's id, as returned when it was made",
        max_length=64,
        examples=["3f2c9a6e1b7d4e0f8a5c2b9d6e1f4a7c"],
    ),
]
FlightId = Annotated[
    str,
    Path(
        description="The flight's id, as POST answered it",
        max_length=64,
        examples=["9c2e4a1b7d3f4e6a8b0c1d2e3f4a5b6c"],
    ),
]


def location(plan_id: str, flight_id: str) -> str:
    return f"/v1/plans/{plan_id}/flights/{flight_id}"


def _plan_not_found(plan_id: str) -> ServiceError:
    return ServiceError(
        404,
        f"there is no plan {plan_id}: it was never made, or it was deleted (with its flights)",
        title="Plan not found",
        slug="plan-not-found",
    )


async def _require_plan(store: FlightPlanStore, plan_id: str) -> None:
    if not await store_call(store.count_stored, [plan_id]):
        raise _plan_not_found(plan_id)


def _check_plan_id(report: FlightReport, plan_id: str) -> None:
    if report.plan_id is not None and report.plan_id != plan_id:
        message = (
            f"the report is of plan {report.plan_id}, not of plan {plan_id}; post it to "
            f"{PREFIX.format(plan_id=report.plan_id)}"
        )
        raise ServiceError(
            422,
            f"plan_id: {message}",
            title="Flight report refused",
            slug="flight-of-another-plan",
            errors=[FieldError(loc="plan_id", message=message, value=report.plan_id)],
        )


@router.post(
    "",
    status_code=201,
    response_model=FlightSummary,
    dependencies=[KeyRequired],
    responses={
        201: {"description": "Stored: the flight's id, and its Location"},
        **responses(400, 401, 404, 413, 422, 503, 507),
    },
    summary="Store a flight's report with its plan",
)
async def post_flight(plan_id: PlanId, report: FlightReport, store: FlightStoreDep) -> Response:
    """Keep the executor's post-flight report (``firedrop fly --post``) with plan ``plan_id``."""
    require_writable(store)
    await _require_plan(store, plan_id)
    _check_plan_id(report, plan_id)
    flight_id, created_at = uuid.uuid4().hex, datetime.now(UTC)
    record = FlightRecord(
        id=flight_id,
        plan_id=plan_id,
        created_at=created_at,
        outcome=report.outcome,
        stack=report.stack,
        predicted_miss_m=report.release.predicted_miss_m,
        flown_samples=len(report.flown),
        report_json=report.model_dump_json(),
    )
    if not await store_call(store.put_flight, record):
        raise _plan_not_found(plan_id)  # Deleted meanwhile: the insert stored nothing.
    summary = FlightSummary.model_validate(record.summary())
    return JSONResponse(
        summary.model_dump(mode="json"),
        status_code=201,
        headers={"Location": location(plan_id, flight_id)},
    )


@router.get(
    "",
    response_model=FlightPage,
    responses=responses(404, 422, 503),
    summary="List a plan's flights, newest first",
)
async def list_flights(
    plan_id: PlanId,
    store: FlightStoreDep,
    limit: Annotated[
        int, Query(ge=1, le=100, description="Flights per page, 1-100", examples=[20])
    ] = 20,
    cursor: Cursor = None,
) -> FlightPage:
    before = decode_cursor(cursor) if cursor else None
    await _require_plan(store, plan_id)
    records = await store_call(store.list_flights, plan_id, limit=limit + 1, before=before)
    items = [FlightSummary.model_validate(r.summary()) for r in records[:limit]]
    next_cursor = None
    if len(records) > limit:
        last = records[limit - 1]
        next_cursor = encode_cursor(last.created_at, last.id)
    return FlightPage(items=items, next_cursor=next_cursor)


@router.get(
    "/{flight_id}",
    response_model=Flight,
    responses=responses(404, 422, 503),
    summary="Get one flight of a plan: its report",
)
async def get_flight(plan_id: PlanId, flight_id: FlightId, store: FlightStoreDep) -> Response:
    record = await store_call(store.get_flight, plan_id, flight_id)
    if record is None or record.report_json is None:
        await _require_plan(store, plan_id)
        raise ServiceError(
            404,
            f"plan {plan_id} has no flight {flight_id} (GET {PREFIX.format(plan_id=plan_id)} "
            "lists those kept)",
            title="Flight not found",
            slug="flight-not-found",
        )
    # The report as stored, not parsed and dumped again: it is the largest part.
    created = record.created_at.astimezone(UTC).isoformat().replace("+00:00", "Z")
    head = json.dumps({"id": record.id, "plan_id": record.plan_id, "created_at": created})
    body = f'{head[:-1]}, "report": {record.report_json}}}'
    return Response(body, media_type="application/json")
