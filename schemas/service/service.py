"""Models of the planning service itself: jobs, pages of plans, health and readiness."""

from datetime import datetime
from typing import Literal

from pydantic import Field

from schemas.core.base import Output
from schemas.plan.plan import PlanSummary

JobState = Literal["queued", "running", "done", "failed"]

MIN_DEADLINE_S = 0.5
"""The shortest ``deadline_s`` a plan may have: a warm default plan takes 0.1-0.5 s, and
below this the heading search cannot finish its first walk (the budget would be a lie)."""


class PlanJob(Output):
    """A plan that is being computed: the answer to ``POST /v1/plans?wait=false``.

    Poll ``location`` until it answers 200 with the plan (or a problem).
    """

    id: str = Field(description="The plan's id, also the job's")
    state: JobState = Field(description="queued, running, done or failed")
    kind: Literal["plan", "replan"] = Field(description="plan or replan")
    created_at: datetime = Field(description="When the service accepted the request (UTC)")
    deadline_s: float = Field(description="Solver wall-time budget of this plan")
    location: str = Field(description="Path to poll: GET answers 202 until the plan is ready")


class PlanPage(Output):
    """One page of stored plans, newest first."""

    items: list[PlanSummary] = Field(description="The plans of this page, without trajectories")
    next_cursor: str | None = Field(
        None, description="Pass as ?cursor= for the next (older) page; None on the last page"
    )


class Health(Output):
    status: Literal["ok"] = Field("ok", description="Always ok: the process answers")
    version: str = Field(description="The service's version")


class WorkerStatus(Output):
    """One solver worker slot (no process ids: those are the host's business)."""

    slot: int = Field(description="The slot's number, 0 to FIREDROP_WORKERS - 1")
    state: Literal["starting", "idle", "busy", "stalled", "failed"] = Field(
        description="starting (building solvers), idle, busy, stalled (not heard for 2 s: "
        "stopped, hung or deadlocked; killed and replaced at 10 s) or failed"
    )
    plans_solved: int = Field(description="Plans this slot has solved since the service started")
    restarts: int = Field(description="Times this slot's worker was replaced")
    note: str | None = Field(None, description="Why its worker was last replaced, if it was")


SolverState = Literal["off", "checking", "cached", "compiling", "done", "failed"]


class SolverProgress(Output):
    """The service's compiled solvers: how many of the libraries its requests meet are
    cached, the default request's counted apart (they are compiled first)."""

    state: SolverState = Field(
        description=(
            "off (FIREDROP_BACKGROUND_COMPILE=false), checking (at start), cached (nothing "
            "to compile), compiling (a background compile runs), done or failed"
        )
    )
    compiled: int = Field(description="Libraries cached, of total")
    total: int = Field(description="Libraries a request of the default node counts meets")
    first_compiled: int = Field(description="The default request's libraries cached")
    first_total: int = Field(
        description="The default request's libraries (compiled first: plans of the "
        "viewer's default request run on them)"
    )
    detail: str = Field("", description="What the compile is doing, or why it failed")


class Readiness(Output):
    """Whether the service can plan now: solvers built, store writable."""

    ready: bool = Field(description="Whether a plan can be solved and stored now")
    workers_ready: int = Field(description="Workers with their solvers built")
    workers: list[WorkerStatus] = Field(description="Every worker slot")
    queue_depth: int = Field(description="Plans waiting for a worker")
    queue_limit: int = Field(description="Most plans that may wait; more are 503")
    store: Literal["ok", "read_only", "full", "unavailable"] = Field(
        description="The plan store: ok, read_only, full or unavailable"
    )
    detail: str = Field(description="What is not ready, in words")
    solvers: SolverProgress | None = Field(
        None,
        description=(
            "The compiled solvers (they do not gate readiness: until its libraries land a "
            "plan is solved on CasADi's VM, slower)"
        ),
    )
