"""The job board's queue logic against both real stores, with a pool the test drives.

The pool here is a stand-in whose results the test sets (no solver runs), so
each path is reached for certain: the row written before ``submit`` returns,
a shutdown giving jobs back, a failure any replica reports, a job taken over
after its lease, a completion refused to the replica that lost the claim.
The plan itself is ``made_up_records.plan``: what is stored is the board's business
here, not the planner's.
"""

from __future__ import annotations

import asyncio
from typing import Any

import pytest
from made_up_records import plan

from server.core.metrics import Metrics
from server.core.problems import ServiceError
from server.jobs import JobBoard
from server.pool import PoolClosed, SolveTask, TaskCancelled, WorkerCrashed
from server.pool.base import PoolStatus, SolveOutcome, WorkerInfo
from server.store import StoreFull, StoreUnavailable

OUTCOME = SolveOutcome(plan={}, solve_ms=1.0, queue_ms=1.0, worker_pid=None)


class DrivenPool:
    """A ``SolverPool`` whose tasks finish when the test says so."""

    def __init__(self) -> None:
        self.tasks: dict[str, asyncio.Future] = {}
        self.submitted: list[SolveTask] = []

    def submit(self, task: SolveTask) -> str:
        task_id = f"t{len(self.submitted)}"
        self.submitted.append(task)
        self.tasks[task_id] = asyncio.get_running_loop().create_future()
        return task_id

    async def result(self, task_id: str) -> SolveOutcome:
        return await self.tasks[task_id]

    def cancel(self, task_id: str) -> bool:
        future = self.tasks[task_id]
        if future.done():
            return False
        future.set_exception(TaskCancelled("cancelled"))
        return True

    def finish(self, index: int, outcome: Any = OUTCOME) -> None:
        future = self.tasks[f"t{index}"]
        if isinstance(outcome, Exception):
            future.set_exception(outcome)
        else:
            future.set_result(outcome)

    def status(self) -> PoolStatus:
        return PoolStatus(True, [WorkerInfo(1, "idle", 0, 0)], 0, 4)

    def queue_depth(self) -> int:
        return 0

    def workers_ready(self) -> int:
        return 1


def board_on(store, lease_s: float = 30.0) -> tuple[JobBoard, DrivenPool]:
    pool = DrivenPool()
    board = JobBoard(pool, store, Metrics(), retention_s=60.0, lease_s=lease_s)
    # The stand-in's plan: a record of the job's own id (the planner's part is not tested here).
    board._record = lambda job, *_: plan(job.id, job.created_at)  # type: ignore[method-assign]
    return board, pool


async def settle(board: JobBoard) -> None:
    for _ in range(50):
        await asyncio.sleep(0.02)
        if not board._background:
            return


def test_a_job_is_in_the_store_before_submit_returns_and_its_plan_after(store):
    async def scenario() -> None:
        board, pool = board_on(store)
        job = await board.submit("plan", {"request": {}}, 5.0)
        row = store.get_job(job.id)
        assert row is not None and row.claimed_by == board.replica and row.state == "queued"
        pool.finish(0)
        assert await board.wait(job, 5.0)
        assert store.get_job(job.id) is None and store.get(job.id) is not None
        assert job.state == "done" and board.get(job.id) is None

    asyncio.run(scenario())


def test_a_shutdown_gives_the_job_back_and_a_crash_is_reported_by_any_replica(store):
    async def scenario() -> None:
        board, pool = board_on(store)
        back = await board.submit("plan", {"request": {}}, 5.0)
        crashed = await board.submit("plan", {"request": {}}, 5.0)
        pool.finish(0, PoolClosed("the service is shutting down"))
        pool.finish(1, WorkerCrashed("the solver worker died (signal 9)"))
        await settle(board)
        row = store.get_job(back.id)
        assert row is not None and row.claimed_by is None and row.state == "queued"
        other, _ = board_on(store)
        seen = await other.lookup(crashed.id)
        assert seen is not None and seen.state == "failed" and seen.error is not None
        assert seen.error.status == 500 and seen.error.title == "Solver worker died"

    asyncio.run(scenario())


def test_a_store_that_refuses_the_job_is_503_and_the_solve_is_dropped(store, monkeypatch):
    def unreachable(*_: object) -> None:
        raise StoreUnavailable("the PostgreSQL plan store (db) cannot be reached")

    async def scenario() -> None:
        board, pool = board_on(store)
        monkeypatch.setattr(store, "add_job", unreachable)
        with pytest.raises(ServiceError) as refused:
            await board.submit("plan", {"request": {}}, 5.0)
        assert refused.value.status == 503 and "cannot be reached" in refused.value.detail
        assert pool.tasks["t0"].exception() is not None  # cancelled before it ran
        assert board._jobs == {}

    asyncio.run(scenario())


def test_a_lapsed_lease_is_taken_over_and_the_old_holder_stores_nothing(store):
    async def scenario() -> None:
        old, old_pool = board_on(store, lease_s=0.5)  # never renews: it does not tend the queue
        job = await old.submit("plan", {"request": {"payload": {"mass_kg": 0.9}}}, 5.0)
        await asyncio.sleep(0.6)
        new, new_pool = board_on(store, lease_s=30.0)
        new.start()
        for _ in range(100):
            if new_pool.submitted:
                break
            await asyncio.sleep(0.05)
        await new.stop_claiming()
        assert new_pool.submitted == [
            SolveTask("plan", {"request": {"payload": {"mass_kg": 0.9}}}, 5.0)
        ]
        old_pool.finish(0)  # the old holder finishes first, but holds nothing now
        assert await old.wait(job, 5.0) and job.plan_json is None and job.remote
        assert store.get(job.id) is None
        new_pool.finish(0)
        await settle(new)
        assert store.get(job.id) is not None and store.get_job(job.id) is None

    asyncio.run(scenario())


def test_a_plan_the_store_could_not_keep_is_not_run_again_later(store, monkeypatch):
    """507 says nothing was stored: the job must not come back and store it after all."""

    def full(*_: object) -> None:
        raise StoreFull("the plan store is full; nothing was stored")

    async def scenario() -> None:
        board, pool = board_on(store)
        job = await board.submit("plan", {"request": {}}, 5.0)
        monkeypatch.setattr(store, "finish_job", full)
        monkeypatch.setattr(store, "fail_job", full)  # not even the failure fits
        pool.finish(0)
        assert await board.wait(job, 5.0)
        assert job.error is not None and job.error.status == 507
        assert store.get_job(job.id) is None  # deleted: no replica will run it again

    asyncio.run(scenario())
