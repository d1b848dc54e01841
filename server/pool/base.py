"""The solver pool's interface: tasks, outcomes, errors and the ``SolverPool`` protocol."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol

TaskKind = Literal["plan", "replan"]


@dataclass(frozen=True)
class TerrainFile:
    """A stored DEM as a worker reads it (``planner.read_dem``): the GeoTIFF as uploaded and
    the vertical datum its upload declared or its CRS said."""

    tiff: bytes
    vertical_datum: str


@dataclass(frozen=True)
class SolveTask:
    """One unit of work for a worker.

    ``payload`` is plain JSON data: ``{"request": ...}`` for a plan,
    ``{"previous_plan": ..., "state": ..., "wind": ...}`` for a re-plan.
    ``max_wall_s`` is the solver's own wall-time limit (IPOPT); the pool
    stops the worker hard if it has not answered ``kill_grace_s`` later.
    ``terrains`` holds the files of the DEMs the request names
    (``environment.terrain.dem_id``), by id: the job board reads them from the store
    when it hands the job over, on whichever replica runs it, so a job's stored payload
    stays the request alone, and the planner never reads a store.
    """

    kind: TaskKind
    payload: dict[str, Any]
    max_wall_s: float
    terrains: Mapping[str, TerrainFile] = field(default_factory=dict)


@dataclass(frozen=True)
class SolveOutcome:
    plan: dict[str, Any]
    solve_ms: float
    queue_ms: float
    worker_pid: int | None


@dataclass(frozen=True)
class WorkerInfo:
    pid: int | None
    state: Literal["starting", "idle", "busy", "stalled", "failed"]
    plans_solved: int
    restarts: int
    task_id: str | None = None
    note: str | None = None
    """Why the slot's worker was last replaced, if it was."""


@dataclass(frozen=True)
class PoolStatus:
    ready: bool
    workers: list[WorkerInfo] = field(default_factory=list)
    queue_depth: int = 0
    queue_limit: int = 0
    detail: str = ""

    @property
    def workers_ready(self) -> int:
        return sum(1 for w in self.workers if w.state in ("idle", "busy"))


class PoolError(Exception):
    """Base of every pool failure; ``str()`` is a sentence for an operator."""


class PoolFull(PoolError):
    def __init__(self, message: str, retry_after_s: int):
        super().__init__(message)
        self.retry_after_s = retry_after_s


class PoolBroken(PoolError):
    """No worker can take work (all failed to start)."""


class PoolClosed(PoolError):
    """The service is shutting down."""


class HeadLost(PoolClosed):
    """The Ray head went away under the task: it goes back to the queue, as at a stop, and
    is finished once the pool has rejoined a head."""


class TaskCancelled(PoolError):
    pass


class WorkerCrashed(PoolError):
    """The worker died while solving this task (signal, segfault, out of memory)."""


class WorkerStalled(PoolError):
    """The worker stopped answering (no heartbeat) on this task, and again on its retry."""


class DeadlineExceeded(PoolError):
    """The worker did not answer within the deadline and was stopped."""


class PlannerFailed(PoolError):
    """The planner raised an unexpected error (a bug); the worker lives on."""


class ScenarioRejected(PoolError):
    """The planner's physics refused the request (``planner.ScenarioError``)."""

    def __init__(self, loc: str, message: str, value: Any = None, limit: Any = None):
        super().__init__(f"{loc}: {message}")
        self.loc = loc
        self.message = message
        self.value = value
        self.limit = limit


class SolverPool(Protocol):
    """What the service needs from whatever computes plans."""

    def submit(self, task: SolveTask) -> str:
        """Queue a task and return its id at once; raise ``PoolFull`` or ``PoolBroken``."""
        ...

    async def result(self, task_id: str) -> SolveOutcome:
        """Wait for the task; raise one of the ``PoolError`` kinds if it produced no plan."""
        ...

    def cancel(self, task_id: str) -> bool:
        """Drop a task that has not started; False if it runs already or is unknown."""
        ...

    def status(self) -> PoolStatus: ...

    def queue_depth(self) -> int:
        """Tasks waiting for a worker (a Prometheus gauge reads it)."""
        ...

    def workers_ready(self) -> int:
        """Workers that have built their solvers and can take work."""
        ...

    async def start(self) -> None: ...

    async def close(self) -> None: ...
