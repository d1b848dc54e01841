"""The solver pool: where plans are computed, behind a small interface.

The service only needs ``submit``, ``result`` and ``cancel`` (plus ``status``
for readiness). ``ProcessPool`` implements them with local worker processes;
a distributed engine can implement the same ``SolverPool`` protocol later
without the routes noticing.
"""

from server.pool.base import (
    DeadlineExceeded,
    HeadLost,
    PlannerFailed,
    PoolBroken,
    PoolClosed,
    PoolError,
    PoolFull,
    PoolStatus,
    ScenarioRejected,
    SolveOutcome,
    SolverPool,
    SolveTask,
    TaskCancelled,
    TerrainFile,
    WorkerCrashed,
    WorkerInfo,
    WorkerStalled,
)

__all__ = [
    "DeadlineExceeded",
    "PlannerFailed",
    "PoolBroken",
    "HeadLost",
    "PoolClosed",
    "PoolError",
    "PoolFull",
    "PoolStatus",
    "ProcessPool",
    "ScenarioRejected",
    "SolveOutcome",
    "SolveTask",
    "SolverPool",
    "TaskCancelled",
    "TerrainFile",
    "WorkerCrashed",
    "WorkerInfo",
    "WorkerStalled",
]


def __getattr__(name: str):
    # The process pool pulls in multiprocessing machinery; load it on first use.
    if name == "ProcessPool":
        from server.pool.processes import ProcessPool

        return ProcessPool
    raise AttributeError(name)
