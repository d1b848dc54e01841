"""The public contract of firedrop: requests, plans and errors, as pydantic models.

The CLI, the REST service, the viewer and ground stations all speak these
models. The planner does not import them; it has plain dataclasses with the
same field names, so a request converts with ``model_dump()`` and a plan
validates with ``Plan.model_validate(result.to_dict())``.
"""

from schemas._envelope import EnvelopeFigures, EnvelopeRequest, EnvelopeResponse
from schemas._plan import (
    CostTerms,
    Entry,
    Footprint,
    Plan,
    PlanStatus,
    PlanSummary,
    PlanTimings,
    ReleaseEvent,
    ReleaseFailure,
    SolverFigures,
    SolverState,
    StageTimes,
    TrajectorySample,
    Verification,
)
from schemas._problem import FieldError, Problem
from schemas._request import (
    BucketRelease,
    Constraints,
    Environment,
    GeodeticPoint,
    HeadingSector,
    ImmediateRelease,
    Nodes,
    Payload,
    PlanRequest,
    PumpRelease,
    Release,
    ReplanRequest,
    Start,
    Terrain,
    Vehicle,
    VehicleState,
    Weights,
    Wind,
)
from schemas._service import Health, PlanJob, PlanPage, Readiness, WorkerStatus

__all__ = [
    "BucketRelease",
    "Constraints",
    "CostTerms",
    "Entry",
    "EnvelopeFigures",
    "EnvelopeRequest",
    "EnvelopeResponse",
    "Environment",
    "FieldError",
    "Footprint",
    "GeodeticPoint",
    "HeadingSector",
    "Health",
    "ImmediateRelease",
    "Nodes",
    "Payload",
    "Plan",
    "PlanJob",
    "PlanPage",
    "PlanRequest",
    "PlanStatus",
    "PlanSummary",
    "PlanTimings",
    "Problem",
    "PumpRelease",
    "Readiness",
    "Release",
    "ReleaseEvent",
    "ReleaseFailure",
    "ReplanRequest",
    "SolverFigures",
    "SolverState",
    "StageTimes",
    "Start",
    "Terrain",
    "TrajectorySample",
    "Vehicle",
    "VehicleState",
    "Verification",
    "Weights",
    "Wind",
    "WorkerStatus",
]
