"""The job board: each accepted plan request, from the store's job queue to a stored plan.

A job is created when a request passes the checks, handed to the solver pool
and written to the store's jobs table (the write runs while the pool solves,
so a waiting client pays nothing for it; a 202 goes out only after it). A
background task validates the plan against ``schemas.Plan`` and stores it, in
the transaction that deletes the job. Whatever this replica holds it renews
the lease of; what nobody holds (a replica died or stopped, this one just
started) it claims while its pool has room, so every accepted job is finished
by some replica, and only the replica holding its claim may store it. Failed
jobs keep their problem in the store for ``job_retention_s``: a poller on any
replica learns why.
"""

from __future__ import annotations

import asyncio
import json
import logging
import os
import socket
import time
import uuid
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import Any, Literal, cast

from pydantic import ValidationError
from starlette.concurrency import run_in_threadpool

from flight.finish import finish
from schemas import Plan
from server.core.metrics import Metrics
from server.core.problems import ServiceError, scenario_problem
from server.job_problems import problem_from_json, problem_json
from server.job_terrains import UnknownDem, dem_ids, terrain_files
from server.pool import (
    DeadlineExceeded,
    HeadLost,
    PlannerFailed,
    PoolBroken,
    PoolClosed,
    PoolError,
    PoolFull,
    ScenarioRejected,
    SolverPool,
    SolveTask,
    TaskCancelled,
    TerrainFile,
    WorkerCrashed,
    WorkerStalled,
)
from server.request_key import reuse_key
from server.store import (
    JobRecord,
    PlanRecord,
    PlanStore,
    StoreError,
    StoreFull,
    StoreReadOnly,
    TerrainStore,
)

log = logging.getLogger("firedrop.server")

JobKind = Literal["plan", "replan"]


@dataclass
class Job:
    id: str
    kind: JobKind
    deadline_s: float
    created_at: datetime = field(default_factory=lambda: datetime.now(UTC))
    accepted: float = field(default_factory=time.monotonic)
    task_id: str | None = None
    replanned_from: str | None = None
    state: Literal["queued", "running", "done", "failed"] = "queued"
    plan_json: str | None = None
    error: ServiceError | None = None
    finished: float | None = None
    done: asyncio.Event = field(default_factory=asyncio.Event)
    payload: dict[str, Any] = field(default_factory=dict)
    remote: bool = False
    """A job another replica holds (read from the store): this one only reports it."""

    @property
    def location(self) -> str:
        return f"/v1/plans/{self.id}"

    def view(self) -> dict[str, Any]:
        """The fields of ``schemas.PlanJob``."""
        return {
            "id": self.id,
            "state": self.state,
            "kind": self.kind,
            "created_at": self.created_at,
            "deadline_s": self.deadline_s,
            "location": self.location,
        }


def store_problem(exc: StoreError) -> ServiceError:
    if isinstance(exc, StoreFull):
        return ServiceError(507, str(exc), slug="store-full")
    if isinstance(exc, StoreReadOnly):
        return ServiceError(
            503,
            str(exc),
            title="Plan store read-only",
            slug="store-read-only",
            headers={"Retry-After": "60"},
        )
    return ServiceError(
        503,
        str(exc),
        title="Plan store unavailable",
        slug="store-unavailable",
        headers={"Retry-After": "30"},
    )


def pool_problem(exc: PoolError) -> ServiceError:
    """The answer for a plan the pool could not produce."""
    if isinstance(exc, ScenarioRejected):
        return scenario_problem(exc.loc, exc.message, exc.value, exc.limit)
    if isinstance(exc, PoolFull):
        return ServiceError(
            503,
            str(exc),
            title="Planner busy",
            slug="queue-full",
            headers={"Retry-After": str(exc.retry_after_s)},
        )
    if isinstance(exc, PoolBroken | PoolClosed | TaskCancelled):
        return ServiceError(
            503,
            str(exc),
            title="Planner unavailable",
            slug="pool-unavailable",
            headers={"Retry-After": "5"},
        )
    if isinstance(exc, DeadlineExceeded):
        return ServiceError(504, str(exc), slug="deadline-exceeded")
    if isinstance(exc, WorkerStalled):
        return ServiceError(
            503,
            str(exc),
            title="Solver worker stopped answering",
            slug="worker-stalled",
            headers={"Retry-After": "5"},
        )
    if isinstance(exc, WorkerCrashed):
        return ServiceError(500, str(exc), title="Solver worker died", slug="worker-crashed")
    if isinstance(exc, PlannerFailed):
        return ServiceError(500, str(exc), title="Planner error", slug="planner-error")
    return ServiceError(500, str(exc), slug="internal")


def given_back_problem(job: Job, exc: PoolClosed | None = None) -> ServiceError:
    """The 503 of a job given back to the store (the service stopping, or its Ray head lost):
    its id, where to poll."""
    lost = isinstance(exc, HeadLost)
    why = f"the planner's Ray head was lost ({exc})" if lost else "the service is stopping"
    return ServiceError(
        503,
        f"{why}: plan {job.id} was accepted and is given back to the queue, "
        f"to be finished when the service is back (or at once by another replica). Poll "
        f"{job.location} for it; do not submit it again",
        title="Planner unavailable" if lost else "Service stopping",
        slug="pool-unavailable" if lost else "service-stopping",
        headers={"Retry-After": "5", "Location": job.location},
        extensions={"plan_id": job.id, "location": job.location},
    )


def _failure_reason(exc: PoolError) -> str:
    return {
        ScenarioRejected: "scenario_rejected",
        DeadlineExceeded: "deadline",
        WorkerCrashed: "worker_crashed",
        WorkerStalled: "worker_stalled",
        PlannerFailed: "planner_error",
    }.get(type(exc), "unavailable")


def replica_id() -> str:
    """This process's name in the job queue's claims: host, pid and a random tail."""
    return f"{socket.gethostname()}:{os.getpid()}:{uuid.uuid4().hex[:6]}"


def _remote_job(row: JobRecord) -> Job:
    """The view of a job from the store, as any replica reports it."""
    job = Job(
        row.id,
        row.kind,  # type: ignore[arg-type]
        row.deadline_s,
        created_at=row.created_at,
        replanned_from=row.replanned_from,
        remote=True,
    )
    job.state = row.state if row.state in ("queued", "running", "failed") else "queued"  # type: ignore[assignment]
    if row.state == "failed" and row.problem_json:
        job.error = problem_from_json(row.problem_json)
    return job


class JobBoard:
    """Accepts plan jobs, completes them into the store, answers where each one is."""

    def __init__(
        self,
        pool: SolverPool,
        store: PlanStore,
        metrics: Metrics,
        retention_s: float = 3600.0,
        max_failed: int = 10_000,
        lease_s: float = 30.0,
    ):
        self._pool = pool
        self._store = store
        self._metrics = metrics
        self._retention_s = retention_s
        self._max_failed = max_failed
        self._lease_s = lease_s
        self.replica = replica_id()
        self._jobs: dict[str, Job] = {}
        self._background: set[asyncio.Task] = set()
        self._queue_task: asyncio.Task | None = None

    async def submit(
        self,
        kind: JobKind,
        payload: dict[str, Any],
        deadline_s: float,
        replanned_from: str | None = None,
        job_id: str | None = None,
    ) -> Job:
        """Queue a job and store it; raises ``ServiceError`` (503/507) if either refuses.

        The pool takes it first (a full pool refuses at once, nothing stored), and
        solves while the job's row is written. ``job_id``: the id its plan is to have (a
        sortie's drop, whose id the sortie gave out first); a fresh one by default.
        """
        self._prune()
        job = Job(job_id or uuid.uuid4().hex, kind, deadline_s, replanned_from=replanned_from)
        job.payload = payload
        self._hand_to_pool(job, await self._terrains(payload))
        row = JobRecord(
            job.id, kind, json.dumps(payload), deadline_s, job.created_at, replanned_from
        )
        try:
            await run_in_threadpool(self._store.add_job, row, self.replica, self._lease_s)
        except StoreError as exc:
            assert job.task_id is not None
            if not self._pool.cancel(job.task_id):
                # Solving already: it completes, finds no job to finish and stores nothing.
                self._start_completion(job)
            raise store_problem(exc) from None
        self._jobs[job.id] = job
        self._start_completion(job)
        return job

    async def _terrains(self, payload: dict[str, Any]) -> dict[str, TerrainFile]:
        """The files of the DEMs a job names (most name none: no store read); raises
        ``UnknownDem`` (422) for one not kept, a 503 or 507 when the store fails."""
        if not dem_ids(payload):
            return {}
        # Both stores keep DEMs beside the plans (server.store.terrains).
        terrains = cast(TerrainStore, self._store)
        try:
            return await run_in_threadpool(terrain_files, terrains, payload)
        except StoreError as exc:
            raise store_problem(exc) from None

    def _hand_to_pool(self, job: Job, terrains: dict[str, TerrainFile]) -> None:
        task = SolveTask(job.kind, job.payload, job.deadline_s, terrains)
        try:
            job.task_id = self._pool.submit(task)
        except PoolError as exc:
            if isinstance(exc, PoolFull):
                self._metrics.rejected.inc()
            raise pool_problem(exc) from None

    def _start_completion(self, job: Job) -> None:
        task = asyncio.get_running_loop().create_task(self._complete(job))
        self._background.add(task)
        task.add_done_callback(self._background.discard)

    def get(self, job_id: str) -> Job | None:
        """A job this replica holds, or None."""
        job = self._jobs.get(job_id)
        if job is not None and job.state in ("queued", "running"):
            job.state = self._live_state(job)
        return job

    async def lookup(self, job_id: str) -> Job | None:
        """The job wherever it is: held here, or in the store (another replica's, or failed)."""
        job = self.get(job_id)
        if job is not None:
            return job
        try:
            row = await run_in_threadpool(self._store.get_job, job_id)
        except StoreError as exc:
            raise store_problem(exc) from None
        return _remote_job(row) if row is not None else None

    async def cancel(self, job: Job) -> bool:
        """Drop a job that has not started; afterwards it is as if it never was (404)."""
        if job.remote or job.task_id is None or not self._pool.cancel(job.task_id):
            return False
        self._jobs.pop(job.id, None)
        try:
            await run_in_threadpool(self._store.delete_job, job.id)
        except StoreError as exc:
            log.warning("job %s cancelled but still in the store: %s", job.id, exc)
        return True

    async def wait(self, job: Job, timeout_s: float) -> bool:
        """Wait for the job to finish; False if it has not after ``timeout_s``."""
        try:
            await asyncio.wait_for(job.done.wait(), timeout_s)
        except TimeoutError:
            return False
        return True

    def start(self) -> None:
        """Take part in the shared queue: renew this replica's leases, claim what nobody holds."""
        self._queue_task = asyncio.get_running_loop().create_task(self._tend_queue())

    async def stop_claiming(self) -> None:
        if self._queue_task is not None:
            self._queue_task.cancel()
            await asyncio.gather(self._queue_task, return_exceptions=True)

    async def drain(self) -> None:
        """Let the completion tasks still running finish (at shutdown, after the pool)."""
        await self.stop_claiming()
        if self._background:
            await asyncio.gather(*self._background, return_exceptions=True)

    def held(self) -> int:
        """Jobs this replica holds that are not finished (queued or running)."""
        return sum(1 for job in self._jobs.values() if job.state in ("queued", "running"))

    def _live_state(self, job: Job) -> Literal["queued", "running"]:
        status = self._pool.status()
        running = any(w.task_id == job.task_id for w in status.workers)
        return "running" if running else "queued"

    async def _tend_queue(self) -> None:
        """Renew this replica's leases and claim waiting jobs, a few times per lease."""
        period = min(1.0, self._lease_s / 3)
        failing = False
        while True:
            try:
                await self._renew()
                await self._claim()
            except StoreError as exc:
                if not failing:
                    log.warning("job queue: %s", exc)
                failing = True
            else:
                if failing:
                    log.info("job queue reachable again")
                failing = False
            await asyncio.sleep(period)

    async def _renew(self) -> None:
        held: dict[str, str] = {
            job_id: self._live_state(job)
            for job_id, job in self._jobs.items()
            if job.state in ("queued", "running")
        }
        if not held:
            return
        kept = await run_in_threadpool(self._store.renew_leases, self.replica, held, self._lease_s)
        for job_id in set(held) - kept:
            job = self._jobs.get(job_id)
            if job is None or job.task_id is None:
                continue  # Finished meanwhile: its row is gone because its plan is stored.
            # The lease ended (this replica stalled, or the store was away) and another
            # replica took the job: let it finish there; a waiter here is told to poll.
            log.warning("job %s was taken over by another replica", job_id)
            if self._pool.cancel(job.task_id):
                self._hand_over(job)

    def _hand_over(self, job: Job) -> None:
        job.remote = True
        self._jobs.pop(job.id, None)
        job.done.set()

    async def _claim(self) -> None:
        """Take waiting jobs while a worker here is idle: fresh requests keep the queue."""
        status = self._pool.status()
        if not status.ready:
            return
        idle = sum(1 for w in status.workers if w.state == "idle")
        room = idle - status.queue_depth
        if room <= 0:
            return
        rows = await run_in_threadpool(self._store.claim_jobs, self.replica, self._lease_s, room)
        for row in rows:
            await self._adopt(row)

    async def _adopt(self, row: JobRecord) -> None:
        """Solve a claimed job here, as if it had been posted here."""
        if row.id in self._jobs:
            return  # Ours already (its lease had lapsed): the claim renewed it, nothing to redo.
        waited_s = (datetime.now(UTC) - row.created_at).total_seconds()
        job = Job(
            row.id,
            row.kind,  # type: ignore[arg-type]
            row.deadline_s,
            created_at=row.created_at,
            accepted=time.monotonic() - max(0.0, waited_s),
            replanned_from=row.replanned_from,
        )
        job.payload = json.loads(row.payload_json)
        try:
            self._hand_to_pool(job, await self._terrains(job.payload))
        except UnknownDem as exc:
            # Its DEM was deleted after the job was accepted: it fails by name, once.
            self._jobs[job.id] = job
            await self._settle(job, exc)
            job.done.set()
            return
        except ServiceError:
            await run_in_threadpool(self._store.release_job, row.id, self.replica)
            return
        log.info("job %s taken from the queue, accepted %.1f s ago", row.id, waited_s)
        self._jobs[job.id] = job
        self._start_completion(job)

    async def _complete(self, job: Job) -> None:
        assert job.task_id is not None
        try:
            outcome = await self._pool.result(job.task_id)
            self._metrics.solve_seconds.labels(job.kind).observe(outcome.solve_ms / 1e3)
            self._metrics.queue_wait_seconds.observe(outcome.queue_ms / 1e3)
            # Validating and serialising a plan takes milliseconds of CPU: keep it off the loop.
            record = await run_in_threadpool(
                self._record, job, outcome.plan, outcome.queue_ms, outcome.solve_ms
            )
            stored = await run_in_threadpool(self._store.finish_job, job.id, self.replica, record)
        except PoolClosed as exc:
            # Shutting down (or the Ray head lost) before the plan was made: back to the
            # queue, for another replica or this one's restart; a waiting client is told
            # where to poll.
            await self._settle(job, given_back_problem(job, exc), release=True)
            if isinstance(exc, HeadLost):  # This replica runs on: it takes the job up again.
                self._jobs.pop(job.id, None)
        except PoolError as exc:
            self._metrics.failures.labels(_failure_reason(exc)).inc()
            await self._settle(job, pool_problem(exc))
        except StoreError as exc:
            log.error("plan %s computed but not stored: %s", job.id, exc)
            self._metrics.failures.labels("store").inc()
            await self._settle(job, store_problem(exc), store_failed=True)
        except ServiceError as exc:
            self._metrics.failures.labels("invalid_plan").inc()
            await self._settle(job, exc)
        except Exception:  # Never leave a waiter hanging, whatever went wrong.
            log.exception("plan job %s failed unexpectedly", job.id)
            self._metrics.failures.labels("internal").inc()
            error = ServiceError(
                500, "the service failed on this plan; see its log", slug="internal"
            )
            await self._settle(job, error)
        else:
            if stored:
                self._metrics.plans.labels(record.status).inc()
                job.plan_json = record.plan_json
                job.state = "done"
                job.finished = time.monotonic()
            else:
                log.warning("job %s: another replica holds it now; this plan is dropped", job.id)
                job.remote = True
            # The store has it now (or the replica that holds it will); pollers find it there.
            self._jobs.pop(job.id, None)
        finally:
            job.done.set()

    async def _settle(
        self, job: Job, error: ServiceError, release: bool = False, store_failed: bool = False
    ) -> None:
        """A job that produced no plan: failed here and in the store, or given back."""
        if job.remote:
            return  # Handed over: the replica that holds it answers for it.
        job.state, job.error, job.finished = "failed", error, time.monotonic()
        try:
            if release:
                await run_in_threadpool(self._store.release_job, job.id, self.replica)
            else:
                await run_in_threadpool(
                    self._store.fail_job,
                    job.id,
                    self.replica,
                    problem_json(error),
                    self._retention_s,
                )
            return
        except StoreError as exc:
            log.warning("job %s: its failure could not be stored: %s", job.id, exc)
        if store_failed:
            # Its client was told nothing was stored (507/503): then nothing may be, later.
            # Deleting frees room where updating needs it (a full disk).
            try:
                await run_in_threadpool(self._store.delete_job, job.id)
                return
            except StoreError:
                pass
        # Its row stays claimed: when the lease ends it is run again, by some replica.
        log.warning("job %s stays in the queue and will be run again", job.id)

    def _record(
        self, job: Job, plan: dict[str, Any], queue_ms: float, solve_ms: float
    ) -> PlanRecord:
        total_ms = (time.monotonic() - job.accepted) * 1e3
        plan = {
            **finish(plan),
            "id": job.id,
            "created_at": job.created_at.isoformat(),
            "replanned_from": job.replanned_from,
            "timings": {"queue_ms": queue_ms, "solve_ms": solve_ms, "total_ms": total_ms},
        }
        try:
            model = Plan.model_validate(plan)
        except ValidationError as exc:
            log.error("planner returned a plan that breaks the contract: %s", exc)
            raise ServiceError(
                500,
                "the planner returned an invalid plan (a bug, logged); report it",
                title="Planner error",
                slug="invalid-plan",
            ) from None
        verification = model.verification
        return PlanRecord(
            id=job.id,
            created_at=job.created_at,
            status=model.status,
            reason=model.reason,
            heading_deg=model.heading_deg,
            miss_distance_m=verification.miss_distance_m if verification else None,
            release_model=model.request.payload.release.model,
            wall_ms=model.solver.wall_ms,
            queue_ms=queue_ms,
            solve_ms=solve_ms,
            total_ms=total_ms,
            replanned_from=job.replanned_from,
            plan_json=model.model_dump_json(),  # pydantic-core's writer: 9x json.dumps's speed
            # A fresh plan (not a re-plan: that depends on the vehicle's state) answers
            # identical requests again if it is safe to (server/request_key.py).
            request_key=reuse_key(
                job.payload["request"],
                model.status,
                model.omitted,
                model.solver.wall_ms,
                job.deadline_s,
            )
            if job.kind == "plan"
            else None,
        )

    def _prune(self) -> None:
        now = time.monotonic()
        failed = [j for j in self._jobs.values() if j.state == "failed"]
        for job in failed:
            if job.finished is not None and now - job.finished > self._retention_s:
                self._jobs.pop(job.id, None)
        if len(failed) > self._max_failed:
            for job in sorted(failed, key=lambda j: j.finished or 0)[
                : len(failed) - self._max_failed
            ]:
                self._jobs.pop(job.id, None)
