"""``/v1/plans/{id}/trajectory``: the plan's trajectory in a ground station's format."""

from __future__ import annotations

import asyncio
import contextlib
import json
from collections.abc import AsyncIterator
from typing import Annotated, Literal

from fastapi import APIRouter, Depends, Path, Query, Request, Response
from starlette.concurrency import run_in_threadpool

from flight.exports import export
from flight.missions.mission import MissionOptions, resolved_heights
from flight.missions.qgc import DEFAULT_VEHICLE, VEHICLE_TYPES
from flight.missions.qgc import FILE_NAME as QGC_FILE_NAME
from flight.missions.waypoints import FILE_NAME as WAYPOINTS_FILE_NAME
from flight.missions.waypoints import HEIGHTS_IN_NAME
from flight.samples import MIN_DT_S, ExportError
from schemas import FieldError
from server.api.deps import JobsDep, KeyRequired, SettingsDep, StoreDep
from server.api.export_examples import export_content, export_description
from server.api.lookup import load_record
from server.core.problems import ServiceError, responses, validation_problem

router = APIRouter(prefix="/v1/plans", tags=["plans"])

Format = Literal[
    "json",
    "csv",
    "mrs",
    "px4",
    "qgc",
    # flight/stacks, flight/missions: PX4/ArduPilot setpoints, parameter files, the MRS sidecar.
    "px4_setpoints",
    "ardupilot_guided",
    "px4_params",
    "ardupilot_params",
    "mrs_meta",
    "ardupilot_waypoints",
]
Vehicle = Literal[
    "quadrotor",
    "coaxial",
    "hexarotor",
    "octorotor",
    "tricopter",
    "dodecarotor",
    "decarotor",
    "generic_multirotor",
]
"""flight/missions/qgc.VEHICLE_TYPES' names (a test keeps the two equal)."""
DEFAULT_DT_S = {"mrs": 0.2, "mrs_meta": 0.2}
"""The MRS loader's (and planner/export.mrs_csv's) 0.2 s; every other format 0.02 s."""

MEDIA_TYPES = {
    "json": "application/json",
    "csv": "text/csv; charset=utf-8",
    "mrs": "text/csv; charset=utf-8",
    "px4": "text/csv; charset=utf-8",
    "qgc": "application/json",
    "px4_setpoints": "text/csv; charset=utf-8",
    "ardupilot_guided": "text/csv; charset=utf-8",
    "px4_params": "text/plain; charset=utf-8",
    "ardupilot_params": "text/plain; charset=utf-8",
    "mrs_meta": "application/json",
    "ardupilot_waypoints": "text/plain; charset=utf-8",
}
FILE_NAMES = {
    "json": "trajectory-{id}.json",
    "csv": "trajectory-{id}.csv",
    "mrs": "trajectory-{id}-mrs.txt",
    "px4": "trajectory-{id}-px4.csv",
    "qgc": QGC_FILE_NAME,  # The fallback warning where QGroundControl shows it (and heights).
    "px4_setpoints": "setpoints-{id}-px4.csv",
    "ardupilot_guided": "setpoints-{id}-ardupilot.csv",
    "px4_params": "limits-{id}-px4.params",
    "ardupilot_params": "limits-{id}-ardupilot.parm",
    "mrs_meta": "trajectory-{id}-mrs.json",
    "ardupilot_waypoints": WAYPOINTS_FILE_NAME,
}
MISSION_FORMATS = ("qgc", "ardupilot_waypoints")


EXPORT_WAIT_S = 5.0
"""How long an export waits for one of the FIREDROP_MAX_EXPORTS slots before 503."""


@contextlib.asynccontextmanager
async def _export_slot(slots: asyncio.Semaphore, limit: int) -> AsyncIterator[None]:
    try:
        await asyncio.wait_for(slots.acquire(), EXPORT_WAIT_S)
    except TimeoutError:
        raise ServiceError(
            503,
            f"{limit} exports are being computed (FIREDROP_MAX_EXPORTS) and none finished "
            f"within {EXPORT_WAIT_S:g} s; try again in a moment, or ask for a larger dt",
            title="Exports busy",
            slug="exports-busy",
            headers={"Retry-After": "2"},
        ) from None
    try:
        yield
    finally:
        slots.release()


def mission_options(
    heights: Annotated[
        Literal["amsl", "relative"] | None,
        Query(
            description="qgc and ardupilot_waypoints: heights above mean sea level (EGM96; "
            "needs the geoid or an AMSL target) or above the planned home; default amsl when "
            "known, else relative (the file name says which)",
            examples=["amsl"],
        ),
    ] = None,
    takeoff: Annotated[
        bool,
        Query(description="qgc and ardupilot_waypoints: a takeoff item first", examples=[True]),
    ] = False,
    land: Annotated[
        bool, Query(description="qgc and ardupilot_waypoints: a land item last", examples=[True])
    ] = False,
) -> MissionOptions:
    """The query parameters of the mission formats (qgc, ardupilot_waypoints)."""
    return MissionOptions(heights=heights, takeoff=takeoff, land=land)


def _export_file(
    plan: dict,
    plan_id: str,
    format: str,
    dt: float,
    max_samples: int,
    vehicle: str | None,
    options: MissionOptions,
) -> tuple[str, str]:
    """The export's text and its file name (a mission's says which heights it holds)."""
    text = export(plan, format, dt, max_samples, vehicle, options)
    heights = HEIGHTS_IN_NAME[resolved_heights(plan, options)] if format in MISSION_FORMATS else ""
    return text, FILE_NAMES[format].format(id=plan_id, heights=heights)


@router.get(
    "/{plan_id}/trajectory",
    dependencies=[KeyRequired],
    responses={
        200: {
            "description": export_description(MEDIA_TYPES),
            "content": export_content(MEDIA_TYPES),
            "headers": {
                "Content-Disposition": {
                    "description": "inline, with the file name of the format",
                    "schema": {"type": "string"},
                    "example": 'inline; filename="trajectory-3f2c9a6e-mrs.txt"',
                }
            },
        },
        **responses(401, 404, 409, 422, 503),
    },
    summary="Export the trajectory: json, csv, mrs, px4 or a QGroundControl .plan",
)
async def trajectory(
    request: Request,
    plan_id: Annotated[
        str,
        Path(description="The plan's id", examples=["3f2c9a6e1b7d4e0f8a5c2b9d6e1f4a7c"]),
    ],
    store: StoreDep,
    jobs: JobsDep,
    settings: SettingsDep,
    options: Annotated[MissionOptions, Depends(mission_options)],
    format: Annotated[
        Format, Query(description="The export format (docs/service.md)", examples=["mrs"])
    ] = "json",
    dt: Annotated[
        float | None,
        Query(
            ge=MIN_DT_S,
            le=10.0,
            description=f"Sample interval, s, from {MIN_DT_S:g}; default 0.2 for mrs, 0.02 "
            "otherwise (not used by qgc and the params formats)",
            examples=[0.2],
        ),
    ] = None,
    vehicle: Annotated[
        Vehicle | None,
        Query(
            description=f"qgc only: the mission's MAV_TYPE, one of {', '.join(VEHICLE_TYPES)}; "
            f"default {DEFAULT_VEHICLE} (the paper's six motors)",
            examples=[DEFAULT_VEHICLE],
        ),
    ] = None,
) -> Response:
    """The trajectory resampled at ``dt``; WGS84 columns too when the request had a target.

    ``mrs`` is the MRS UAV system trajectory loader's ``x,y,z,heading`` (ENU
    yaw); ``px4`` is local NED with yaw = bearing; ``qgc`` is a waypoint
    fallback that cannot reproduce the dive's timing (the file says so).
    """

    dt = DEFAULT_DT_S.get(format, 0.02) if dt is None else dt
    job = jobs.get(plan_id)
    if job is not None and job.state in ("queued", "running"):
        raise ServiceError(
            409,
            f"plan {plan_id} is still {job.state}; export it once GET /v1/plans/{plan_id} "
            "answers 200",
            title="Plan not ready",
            slug="plan-not-ready",
        )
    record = await load_record(store, plan_id)
    try:
        async with _export_slot(request.app.state.exports, settings.max_exports):
            plan = json.loads(record.plan_json)
            text, filename = await run_in_threadpool(
                _export_file,
                plan,
                plan_id,
                format,
                dt,
                settings.max_export_samples,
                vehicle,
                options,
            )
    except ExportError as exc:
        error = FieldError(loc=exc.loc, message=exc.message, value=exc.value, limit=exc.limit)
        if exc.loc in ("dt", "format", "vehicle", "heights", "request.target"):
            raise validation_problem([error], f"cannot export {format}: {exc}") from None
        raise ServiceError(
            409,
            f"cannot export plan {plan_id}: {exc.message}",
            title="Nothing to export",
            slug="nothing-to-export",
            errors=[error],
        ) from None
    return Response(
        text,
        media_type=MEDIA_TYPES[format],
        headers={"Content-Disposition": f'inline; filename="{filename}"'},
    )
