"""``/v1/sorties``: hold a fire line with several drops and vehicles, as one job; poll it;
each vehicle's whole sortie as a mission file."""

from __future__ import annotations

import json
from typing import Annotated, Literal

from fastapi import APIRouter, Path, Query, Request, Response
from fastapi.responses import JSONResponse
from starlette.concurrency import run_in_threadpool

import schemas
from schemas import MIN_DEADLINE_S, Sortie, SortieJob, SortieRequest
from server.api.admission import check_scenario, require_writable, resolve_deadline
from server.api.deps import KeyRequired, SettingsDep, StoreDep
from server.api.json_body import StrictJsonRoute
from server.core.problems import ServiceError, responses
from server.job_problems import problem_from_json
from server.sorties import SortieBoard, sortie_location
from server.store import SortieRecord

router = APIRouter(prefix="/v1/sorties", tags=["sorties"], route_class=StrictJsonRoute)

SortieId = Annotated[
    str,
    Path(
        description="The sortie's id, as returned when it was accepted",
        max_length=64,
        examples=["5b1e2c9a6f3d4e7a8c0b1d2e3f4a5b6c"],
    ),
]
Deadline = Annotated[
    float | None,
    Query(
        ge=MIN_DEADLINE_S,
        description="Solver wall-time budget of each drop's plan, seconds (default "
        "FIREDROP_DEFAULT_DEADLINE_S, at most FIREDROP_MAX_DEADLINE_S)",
        examples=[5.0],
    ),
]


def _board(request: Request) -> SortieBoard:
    return request.app.state.sorties


def _job_answer(record: SortieRecord, done: int) -> JSONResponse:
    total = len(json.loads(record.layout_json)["plan_ids"])
    job = SortieJob(
        id=record.id,
        state="running",
        created_at=record.created_at,
        location=sortie_location(record.id),
        drops_total=total,
        drops_done=done,
    )
    headers = {"Location": job.location, "Retry-After": "1"}
    return JSONResponse(job.model_dump(mode="json"), status_code=202, headers=headers)


async def _check_drops(request: SortieRequest, settings) -> None:
    """The admission checks of a plan, on one drop of each vehicle: a refusal names the
    sortie's field (``drop.nodes``; a vehicle's physics as the planner words it)."""
    for vehicle in request.vehicles:
        drop = schemas.PlanRequest(
            vehicle=vehicle.vehicle,
            payload=vehicle.payload,
            environment=request.environment,
            start=request.drop.start,
            constraints=request.drop.constraints,
            nodes=request.drop.nodes,
            safety=request.drop.safety,
        )
        try:
            await check_scenario(drop, settings)
        except ServiceError as exc:
            for error in exc.errors:
                if error.loc == "nodes":
                    error.loc = "drop.nodes"
            raise


@router.post(
    "",
    status_code=202,
    response_model=SortieJob,
    responses={
        202: {"model": SortieJob, "description": "Accepted: poll Location for the sortie"},
        **responses(400, 401, 413, 422, 503, 507),
    },
    dependencies=[KeyRequired],
    summary="Plan a sortie along a fire line (async job)",
)
async def create_sortie(
    request: SortieRequest,
    http: Request,
    store: StoreDep,
    settings: SettingsDep,
    deadline_s: Deadline = None,
) -> Response:
    """Lay the drops out along the held side of ``fire_line``, route them over the vehicles
    (OR-Tools) and plan each drop as a plan of its own (``GET /v1/plans/{plan_id}``), in
    parallel on the service's pool. Answers 202 at once; poll ``Location``."""
    deadline = resolve_deadline(deadline_s, settings)
    require_writable(store)
    await _check_drops(request, settings)
    record = await _board(http).submit(request, deadline)
    return _job_answer(record, 0)


@router.get(
    "/{sortie_id}",
    response_model=Sortie,
    responses={
        202: {"model": SortieJob, "description": "Still being planned: poll again"},
        **responses(404, 422, 500, 503),
    },
    summary="Get a sortie (202 while its drops are being planned)",
)
async def get_sortie(sortie_id: SortieId, http: Request) -> Response:
    record, done = await _board(http).lookup(sortie_id)
    if record is None:
        raise ServiceError(404, f"there is no sortie {sortie_id}", slug="sortie-not-found")
    if record.state == "failed" and record.problem_json:
        raise problem_from_json(record.problem_json)
    if record.state == "running" or record.sortie_json is None:
        return _job_answer(record, done)
    return Response(record.sortie_json, media_type="application/json")


@router.get(
    "/{sortie_id}/mission",
    responses={
        200: {"description": "The vehicle's whole sortie as a mission file"},
        **responses(401, 404, 409, 422, 503),
    },
    dependencies=[KeyRequired],
    summary="A vehicle's whole sortie as a QGC .plan or an ArduPilot .waypoints mission",
)
async def sortie_mission(
    sortie_id: SortieId,
    http: Request,
    store: StoreDep,
    vehicle: Annotated[
        str,
        Query(min_length=1, max_length=40, description="The vehicle's name", examples=["alpha"]),
    ],
    format: Annotated[
        Literal["qgc", "ardupilot_waypoints"],
        Query(description="qgc or ardupilot_waypoints", examples=["qgc"]),
    ] = "qgc",
) -> Response:
    from sortie.missions import MissionError, sortie_mission_file

    record, _ = await _board(http).lookup(sortie_id)
    if record is None:
        raise ServiceError(404, f"there is no sortie {sortie_id}", slug="sortie-not-found")
    if record.sortie_json is None:
        raise ServiceError(
            409, f"sortie {sortie_id} is still being planned; poll it first", slug="sortie-running"
        )
    sortie = json.loads(record.sortie_json)
    ids = [d["plan_id"] for d in sortie["drops"] if d["vehicle"] == vehicle and d["plan_id"]]

    def plans() -> dict[str, dict]:
        found = {}
        for plan_id in ids:
            stored = store.get(plan_id)
            if stored is not None:
                found[plan_id] = json.loads(stored.plan_json)
        return found

    try:
        name, text = sortie_mission_file(sortie, await run_in_threadpool(plans), vehicle, format)
    except MissionError as exc:
        raise ServiceError(
            422,
            f"{exc.loc} {exc.message}",
            slug="invalid-request",
            errors=[schemas.FieldError(loc=exc.loc, message=exc.message, value=vehicle)],
        ) from None
    media = "application/json" if format == "qgc" else "text/plain"
    headers = {"Content-Disposition": f'attachment; filename="{name}"'}
    return Response(text, media_type=media, headers=headers)
