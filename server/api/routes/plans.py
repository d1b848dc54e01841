"""``/v1/plans``: plan a drop, poll it, list, delete, and re-plan from the vehicle's state."""

from __future__ import annotations

import json
from datetime import UTC, datetime
from typing import Annotated

from fastapi import APIRouter, Path, Query, Response
from fastapi.responses import JSONResponse
from pydantic import BeforeValidator, Field
from starlette.concurrency import run_in_threadpool

from schemas import (
    MIN_DEADLINE_S,
    FieldError,
    Plan,
    PlanJob,
    PlanPage,
    PlanRequest,
    PlanStatus,
    PlanSummary,
    ReplanRequest,
)
from server.api.admission import check_dem, check_scenario, require_writable, resolve_deadline
from server.api.deps import (
    InFlightDep,
    JobsDep,
    KeyRequired,
    MetricsDep,
    SettingsDep,
    StoreDep,
    TerrainStoreDep,
)
from server.api.json_body import StrictJsonRoute
from server.api.lookup import load_record, store_call
from server.api.pages import Cursor, decode_cursor, encode_cursor
from server.api.plan_reuse import REUSED_FROM_DESCRIPTION, REUSED_FROM_HEADER, answer_repeat
from server.core.config import Settings
from server.core.problems import ServiceError, responses, validation_problem
from server.jobs import Job, JobBoard
from server.request_key import request_key

router = APIRouter(prefix="/v1/plans", tags=["plans"], route_class=StrictJsonRoute)

PlanId = Annotated[
    str,
    Path(
        description="The plan's id, as returned when it was made",
        examples=["3f2c9a6e1b7d4e0f8a5c2b9d6e1f4a7c"],
    ),
]
Wait = Annotated[
    bool,
    Query(
        description="Wait for the plan (201), or answer 202 at once with a Location to poll",
        examples=[True],
    ),
]
Deadline = Annotated[
    float | None,
    Query(
        ge=MIN_DEADLINE_S,
        description=f"Solver wall-time budget in seconds, at least {MIN_DEADLINE_S:g} (default "
        "FIREDROP_DEFAULT_DEADLINE_S, at most FIREDROP_MAX_DEADLINE_S)",
        examples=[5.0],
    ),
]

Reuse = Annotated[
    bool,
    Query(
        description="With wait=true: answer an identical request's stored plan without "
        f"solving again (201, header {REUSED_FROM_HEADER}); false: always solve afresh. Only "
        "optimal plans that left nothing out and finished inside their deadline are answered "
        "again. wait=false always queues a job",
        examples=[True],
    ),
]

_PLAN_ANSWERS = {
    201: {"model": Plan, "description": "The plan (also when infeasible: see status, reason)"},
    202: {"model": PlanJob, "description": "Accepted: poll Location for the plan"},
    **responses(400, 401, 404, 413, 422, 500, 503, 504, 507),
}


def _job_answer(job: Job) -> JSONResponse:
    body = PlanJob.model_validate(job.view()).model_dump(mode="json")
    return JSONResponse(
        body, status_code=202, headers={"Location": job.location, "Retry-After": "1"}
    )


async def _answer(job: Job, jobs: JobBoard, wait: bool, settings: Settings) -> Response:
    if wait and await jobs.wait(job, job.deadline_s + settings.kill_grace_s + 1.0):
        if job.error is not None:
            raise job.error
        if job.plan_json is None:  # Another replica took it over: it stores the plan.
            return _job_answer(job)
        return Response(
            job.plan_json,
            status_code=201,
            media_type="application/json",
            headers={"Location": job.location},
        )
    # Not waiting, or still queued behind others: the client polls Location.
    return _job_answer(job)


_CREATE_ANSWERS = {
    **_PLAN_ANSWERS,
    201: {
        **_PLAN_ANSWERS[201],
        "headers": {
            REUSED_FROM_HEADER: {
                "description": REUSED_FROM_DESCRIPTION,
                "schema": {"type": "string"},
            }
        },
    },
}


@router.post(
    "",
    status_code=201,
    response_model=Plan,
    responses=_CREATE_ANSWERS,
    dependencies=[KeyRequired],
    summary="Plan a drop",
)
async def create_plan(
    request: PlanRequest,
    store: StoreDep,
    terrains: TerrainStoreDep,
    jobs: JobsDep,
    settings: SettingsDep,
    metrics: MetricsDep,
    in_flight: InFlightDep,
    wait: Wait = True,
    deadline_s: Deadline = None,
    reuse: Reuse = True,
) -> Response:
    """Plan the dive-release-recover drop of ``request``.

    ``infeasible`` and ``solver_failed`` plans are answers too (201), with
    their reason: the request was fine, the sky is not. With ``wait=true`` an
    identical request planned before is answered from the store at once (one being
    planned now: once it is planned), unless ``reuse=false``; ``wait=false`` always
    queues a job (its 202 is the contract).
    """
    deadline = resolve_deadline(deadline_s, settings)
    require_writable(store)
    await check_dem(request, terrains)
    await check_scenario(request, settings)
    dumped = request.model_dump(mode="json")
    if not (reuse and wait and settings.plan_reuse):
        job = await jobs.submit("plan", {"request": dumped}, deadline)
        return await _answer(job, jobs, wait, settings)
    key = request_key(dumped)
    answered = await answer_repeat(store, metrics, in_flight, dumped, key)
    if answered is not None:
        return answered
    # No await between the look-up above and this mark: a repeat arriving now waits.
    with in_flight.solving(key):
        job = await jobs.submit("plan", {"request": dumped}, deadline)
        return await _answer(job, jobs, wait, settings)


UnixSeconds = Annotated[float, Field(ge=0.0, le=253402300799.0)]
"""A time as Unix seconds, up to the end of the year 9999."""


def _iso_only(value: object) -> object:
    """Leave numbers to :data:`UnixSeconds` (and its bounds): pydantic would read them
    as datetimes without any."""
    if isinstance(value, str):
        try:
            float(value)
        except ValueError:
            return value
        raise ValueError("a number: read as Unix seconds")
    return value


IsoTime = Annotated[datetime, BeforeValidator(_iso_only)]


def _as_datetime(value: datetime | float | None) -> datetime | None:
    if value is None or isinstance(value, datetime):
        return value
    return datetime.fromtimestamp(value, tz=UTC)


@router.get(
    "",
    response_model=PlanPage,
    responses=responses(422, 503),
    summary="List plans, newest first",
)
async def list_plans(
    store: StoreDep,
    limit: Annotated[
        int, Query(ge=1, le=500, description="Plans per page, 1-500", examples=[20])
    ] = 50,
    cursor: Cursor = None,
    since: Annotated[
        IsoTime | UnixSeconds | None,
        Query(
            description="Plans created at or after: ISO 8601, or Unix seconds",
            examples=["2026-12-16T08:00:00Z"],
        ),
    ] = None,
    until: Annotated[
        IsoTime | UnixSeconds | None,
        Query(
            description="Plans created before: ISO 8601, or Unix seconds",
            examples=["2026-12-17T00:00:00Z"],
        ),
    ] = None,
    status: Annotated[
        PlanStatus | None,
        Query(description="Only plans of this status", examples=["optimal"]),
    ] = None,
    stored_after: Annotated[
        int | None,
        Query(
            ge=0,
            le=2**62,
            description="Sync: the plans stored after the one with this seq, oldest first "
            "(0: from the start). Pass the largest seq seen; no plan is ever missed",
            examples=[0],
        ),
    ] = None,
) -> PlanPage:
    """Newest first by ``created_at`` (pages by ``cursor``), or in store order after
    ``stored_after``: a plan accepted early but stored late has a later ``seq``."""
    if stored_after is not None and cursor:
        raise validation_problem(
            [
                FieldError(
                    loc="stored_after",
                    message="is a sync position of its own: leave out cursor "
                    "(the next page is stored_after=<the page's last seq>)",
                    value=stored_after,
                )
            ]
        )
    # pydantic reads "217" as a datetime in Unix seconds: the schema says so too.
    since, until = _as_datetime(since), _as_datetime(until)
    before = decode_cursor(cursor) if cursor else None  # An empty cursor is none.
    records = await run_in_threadpool(
        lambda: store.list(
            limit=limit + 1,
            before=before,
            since=since,
            until=until,
            status=status,
            stored_after=stored_after,
        )
    )
    items = [PlanSummary.model_validate(r.summary()) for r in records[:limit]]
    next_cursor = None
    if len(records) > limit and stored_after is None:
        last = records[limit - 1]
        next_cursor = encode_cursor(last.created_at, last.id)
    return PlanPage(items=items, next_cursor=next_cursor)


@router.get(
    "/{plan_id}",
    response_model=Plan,
    responses={
        200: {
            "description": "The plan",
            "headers": {
                REUSED_FROM_HEADER: {
                    "description": REUSED_FROM_DESCRIPTION,
                    "schema": {"type": "string"},
                }
            },
        },
        202: {"model": PlanJob, "description": "Still being computed: poll again"},
        **responses(404, 422, 500, 503, 504, 507),
    },
    summary="Get a plan (202 while it is being computed)",
)
async def get_plan(plan_id: PlanId, store: StoreDep, jobs: JobsDep) -> Response:
    # A job is in this replica or in the store until its plan is stored, in the one
    # transaction: looking for the job first, the plan is there whenever the job is not.
    job = await jobs.lookup(plan_id)
    if job is not None and job.state == "failed" and job.error is not None:
        raise job.error
    if job is not None and job.state in ("queued", "running"):
        return _job_answer(job)
    record = await load_record(store, plan_id)
    reused = {REUSED_FROM_HEADER: record.reused_from} if record.reused_from else None
    return Response(record.plan_json, media_type="application/json", headers=reused)


@router.delete(
    "/{plan_id}",
    status_code=204,
    dependencies=[KeyRequired],
    responses=responses(401, 404, 409, 422, 503),
    summary="Delete a plan",
)
async def delete_plan(plan_id: PlanId, store: StoreDep, jobs: JobsDep) -> Response:
    job = await jobs.lookup(plan_id)
    if job is not None and job.state in ("queued", "running"):
        if not await jobs.cancel(job):
            raise ServiceError(
                409,
                f"plan {plan_id} is being computed right now; delete it once it is done",
                slug="plan-running",
            )
        return Response(status_code=204)
    if not await store_call(store.delete, plan_id):
        raise ServiceError(404, f"there is no plan {plan_id}", slug="plan-not-found")
    return Response(status_code=204)


@router.post(
    "/{plan_id}/replan",
    status_code=201,
    response_model=Plan,
    responses={**_PLAN_ANSWERS, **responses(409)},
    dependencies=[KeyRequired],
    summary="Re-plan from the vehicle's current state (warm start)",
)
async def replan(
    plan_id: PlanId,
    request: ReplanRequest,
    store: StoreDep,
    jobs: JobsDep,
    settings: SettingsDep,
    wait: Wait = True,
    deadline_s: Deadline = None,
) -> Response:
    """Re-plan along stored plan ``plan_id`` from ``state``, optionally with new wind.

    The heading is kept and the solver starts from the stored solution. The
    new plan is stored under its own id, with ``replanned_from`` set.
    """
    deadline = resolve_deadline(deadline_s, settings)
    require_writable(store)
    record = await load_record(store, plan_id)
    previous = json.loads(record.plan_json)
    if not previous.get("trajectory"):
        raise ServiceError(
            409,
            f"plan {plan_id} is {previous.get('status')}: it has no trajectory to re-plan "
            "along. Plan anew from the current state instead",
            slug="nothing-to-replan",
        )
    payload = {
        "previous_plan": previous,
        "state": request.state.model_dump(mode="json"),
        "wind": request.wind.model_dump(mode="json") if request.wind else None,
        "risk": request.risk.model_dump(mode="json"),
    }
    job = await jobs.submit("replan", payload, deadline, replanned_from=plan_id)
    return await _answer(job, jobs, wait, settings)
