"""``ProcessPool``: solver worker processes on this machine, one thread watching each.

Each slot owns one worker process and one thread in the service process. The
thread takes the next task from a bounded queue, hands it to its worker over
a pipe and waits for the answer, the worker's death, or the task's deadline,
whichever comes first. A dead or overrunning worker is killed and a fresh
one built in its place; only the task it was solving fails, with a clear
error. Everything else (the queue, the other workers) carries on.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import logging
import math
import multiprocessing
import signal
import threading
import time
import uuid
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from multiprocessing.connection import Connection, wait
from typing import Any

from server.pool.base import (
    DeadlineExceeded,
    PlannerFailed,
    PoolBroken,
    PoolClosed,
    PoolError,
    PoolFull,
    PoolStatus,
    ScenarioRejected,
    SolveOutcome,
    SolveTask,
    TaskCancelled,
    WorkerCrashed,
    WorkerInfo,
    WorkerStalled,
)
from server.pool.heartbeat import RETRIES, Heartbeat, hear, silence_words
from server.pool.worker import worker_main

log = logging.getLogger("firedrop.pool")

_RESTART_BACKOFF_MAX_S = 30.0

SHAPE_BUILD_ALLOWANCE_S = 30.0
"""Added to a task's kill time while its worker builds a problem, far above any build, so
that no build is mistaken for a stuck solve; once built, only the time it took stays
added. A build is not the plan's solve budget."""

MAX_BUILDS_ALLOWED = 12
"""Builds one task may announce: a plan and its conventional drop each need up to three
problems and the heading search's two solver variants
(planner.compiled.problems.ProblemCache.prepare), built once each, 10 at most. The cap
sits above that so an honest cold plan gets every allowance, and bounds what a worker
can add to its kill time: announcements past 12 extend nothing."""

IDLE_CHECK_S = 0.5
"""How often an idle slot checks that its worker still lives."""

_DEAD = object()


def build_allowance_s(announced: list[float | None]) -> float:
    """Seconds a task's kill time moves on for the builds its worker announced.

    ``None`` announces a build: :data:`SHAPE_BUILD_ALLOWANCE_S` while it runs; a
    number ends one: only the build's own time (at most the allowance) stays. Past
    :data:`MAX_BUILDS_ALLOWED` builds, announcements extend nothing.
    """
    allowance, builds = 0.0, 0
    for seconds in announced:
        if seconds is None:
            builds += 1
            if builds <= MAX_BUILDS_ALLOWED:
                allowance += SHAPE_BUILD_ALLOWANCE_S
        elif builds <= MAX_BUILDS_ALLOWED:
            allowance += min(float(seconds), SHAPE_BUILD_ALLOWANCE_S) - SHAPE_BUILD_ALLOWANCE_S
    return allowance


@dataclass
class _Pending:
    id: str
    task: SolveTask
    future: concurrent.futures.Future = field(default_factory=concurrent.futures.Future)
    submitted: float = field(default_factory=time.monotonic)
    started: float | None = None
    stalls: int = 0
    """Workers that stopped answering on this task (it is retried :data:`RETRIES` times)."""


@dataclass
class _Slot:
    index: int
    process: Any = None
    conn: Connection | None = None
    state: str = "starting"
    pid: int | None = None
    plans_solved: int = 0
    restarts: int = 0
    task_id: str | None = None
    tried_once: bool = False
    thread: threading.Thread | None = None
    heartbeat: Heartbeat = field(default_factory=Heartbeat)
    note: str | None = None
    """Why its worker was last replaced, for ``/readyz``."""


def _describe_exit(code: int | None) -> str:
    if code is None:
        return "stopped answering"
    if code < 0:
        try:
            return f"was killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"was killed by signal {-code}"
    return f"exited with code {code}"


class ProcessPool:
    """Solver workers as local processes; implements ``SolverPool``.

    Parameters
    ----------
    size
        Number of worker processes.
    queue_limit
        Tasks that may wait for a worker; one more is refused with ``PoolFull``.
    kill_grace_s
        A worker still busy ``max_wall_s + kill_grace_s`` after it took a task
        is killed and replaced.
    start_timeout_s
        A worker that has not built its solvers by then is killed and retried.
    on_restart
        Called with the reason ("crashed", "deadline", "start_failed") each
        time a worker is replaced; the service counts them in its metrics.
    """

    def __init__(
        self,
        size: int,
        queue_limit: int,
        kill_grace_s: float = 3.0,
        start_timeout_s: float = 180.0,
        on_restart: Callable[[str], None] | None = None,
        worker_target: Callable[[Connection], None] = worker_main,
    ):
        self._size = size
        self._queue_limit = queue_limit
        self._kill_grace_s = kill_grace_s
        self._start_timeout_s = start_timeout_s
        self._on_restart = on_restart or (lambda reason: None)
        self._worker_target = worker_target
        self._context = multiprocessing.get_context("spawn")
        self._cond = threading.Condition()
        self._waiting: deque[_Pending] = deque()
        self._tasks: dict[str, _Pending] = {}
        self._slots = [_Slot(i) for i in range(size)]
        self._closing = threading.Event()
        self._mean_solve_s = 1.0

    # The SolverPool interface.

    async def start(self) -> None:
        """Start every slot; workers build their solvers in the background."""
        for slot in self._slots:
            slot.thread = threading.Thread(
                target=self._run_slot,
                args=(slot,),
                name=f"firedrop-slot-{slot.index}",
                daemon=True,
            )
            slot.thread.start()

    def submit(self, task: SolveTask) -> str:
        with self._cond:
            if self._closing.is_set():
                raise PoolClosed("the service is shutting down; try again when it is back")
            if self._broken():
                raise PoolBroken("no solver worker could be started; the service log says why")
            idle = sum(1 for s in self._slots if s.state == "idle")
            if len(self._waiting) >= self._queue_limit + idle:
                raise PoolFull(
                    f"all {self._size} solver workers are busy and {len(self._waiting)} plans "
                    f"are waiting (the limit); try again in a moment",
                    self._retry_after_s(),
                )
            pending = _Pending(uuid.uuid4().hex, task)
            self._waiting.append(pending)
            self._tasks[pending.id] = pending
            self._cond.notify()
        return pending.id

    async def result(self, task_id: str) -> SolveOutcome:
        pending = self._tasks.get(task_id)
        if pending is None:
            raise PoolError(f"no task {task_id} in this pool")
        try:
            return await asyncio.wrap_future(pending.future)
        except concurrent.futures.CancelledError:
            raise TaskCancelled(f"task {task_id} was cancelled before it started") from None
        finally:
            self._tasks.pop(task_id, None)

    def cancel(self, task_id: str) -> bool:
        with self._cond:
            pending = self._tasks.get(task_id)
            if pending is None or pending.started is not None or pending.stalls:
                return False
            try:
                self._waiting.remove(pending)
            except ValueError:
                return False
            return pending.future.cancel()

    def status(self) -> PoolStatus:
        with self._cond:
            workers = [
                WorkerInfo(
                    s.pid,
                    self._live_state(s),  # type: ignore[arg-type]
                    s.plans_solved,
                    s.restarts,
                    s.task_id,
                    s.note,
                )
                for s in self._slots
            ]
            depth = len(self._waiting)
            started = all(s.tried_once for s in self._slots)
        live = sum(1 for w in workers if w.state in ("idle", "busy"))
        ready = started and live > 0 and not self._closing.is_set()
        if self._closing.is_set():
            detail = "shutting down"
        elif not started:
            detail = f"building solvers: {live} of {self._size} workers ready"
        elif live == 0:
            detail = f"no worker is running ({self._size} starting or failed)"
        else:
            detail = f"{live} of {self._size} workers ready"
        stalled = [i for i, w in enumerate(workers) if w.state == "stalled"]
        if stalled:
            which = ", ".join(str(i) for i in stalled)
            detail += f"; worker {which} stopped answering (killed and replaced if it stays so)"
        return PoolStatus(ready, workers, depth, self._queue_limit, detail)

    @staticmethod
    def _live_state(slot: _Slot) -> str:
        """The slot's state, "failed" at once for an idle worker that has exited, "stalled"
        for a worker that has not been heard for ``heartbeat.STALE_S``."""
        process = slot.process
        if slot.state == "idle" and (process is None or wait([process.sentinel], 0)):
            return "failed"
        if slot.state in ("idle", "busy") and slot.heartbeat.stale():
            return "stalled"
        return slot.state

    async def close(self, timeout_s: float = 10.0) -> None:
        """Refuse new work and give back at once what waits and what runs: every such task
        fails with ``PoolClosed`` (the job board gives its job back to the store), and the
        busy workers are killed; ``timeout_s`` bounds the wait for their slots."""
        await asyncio.to_thread(self._close, timeout_s)

    # Internals.

    def queue_depth(self) -> int:
        return len(self._waiting)

    def workers_ready(self) -> int:
        return sum(1 for s in self._slots if s.state in ("idle", "busy"))

    def _broken(self) -> bool:
        return all(s.tried_once and s.state == "failed" for s in self._slots)

    def _retry_after_s(self) -> int:
        live = max(1, sum(1 for s in self._slots if s.state in ("idle", "busy")))
        seconds = (len(self._waiting) + 1) * self._mean_solve_s / live
        return int(min(30, max(1, math.ceil(seconds))))

    def _close(self, timeout_s: float) -> None:
        with self._cond:
            self._closing.set()
            while self._waiting:
                pending = self._waiting.popleft()
                if not pending.future.done():
                    pending.future.set_exception(PoolClosed("the service is shutting down"))
            self._cond.notify_all()
            busy = [slot for slot in self._slots if slot.state == "busy"]
        for slot in busy:
            self._abandon(slot)
        give_up = time.monotonic() + timeout_s
        for slot in self._slots:
            if slot.thread is not None:
                slot.thread.join(max(0.0, give_up - time.monotonic()))
        for slot in self._slots:
            self._kill(slot)
            if slot.thread is not None:
                slot.thread.join(2.0)

    def _abandon(self, slot: _Slot) -> None:
        """Stop a busy worker at once: its slot's thread sees it die and gives its task back
        (``PoolClosed``, the pool is closing)."""
        process = slot.process
        if process is not None and process.is_alive():
            process.kill()

    def _run_slot(self, slot: _Slot) -> None:
        backoff = 1.0
        while not self._closing.is_set():
            if not self._worker_alive(slot):
                if not self._spawn(slot):
                    if self._closing.is_set():
                        break
                    self._on_restart("start_failed")
                    self._closing.wait(backoff)
                    backoff = min(backoff * 2, _RESTART_BACKOFF_MAX_S)
                    continue
                backoff = 1.0
            pending = self._take(slot)
            if pending is None:
                break
            if pending is _DEAD:
                self._kill(slot)
                continue
            assert isinstance(pending, _Pending)
            self._execute(slot, pending)
        self._stop(slot)

    def _worker_alive(self, slot: _Slot) -> bool:
        return slot.process is not None and slot.process.is_alive()

    def _spawn(self, slot: _Slot) -> bool:
        """Start a worker and wait until it has built its solvers; False if it could not."""
        self._kill(slot)
        parent, child = self._context.Pipe(duplex=True)
        process = self._context.Process(
            target=self._worker_target,
            args=(child,),
            name=f"firedrop-worker-{slot.index}",
            daemon=True,
        )
        with self._cond:
            slot.state, slot.task_id = "starting", None
        process.start()
        child.close()
        with self._cond:
            slot.process, slot.conn, slot.pid = process, parent, process.pid
        ready = wait([parent, process.sentinel], timeout=self._start_timeout_s)
        message: Any = None
        if parent in ready:
            try:
                message = parent.recv()
            except (EOFError, OSError):
                message = None
        ok = isinstance(message, tuple) and message[0] == "ready"
        slot.heartbeat.heard()
        with self._cond:
            slot.tried_once = True
            slot.state = "idle" if ok else "failed"
            self._cond.notify_all()
        if ok:
            log.info(
                "solver worker %d (pid %d) ready in %.0f ms", slot.index, message[1], message[2]
            )
            return True
        if isinstance(message, tuple) and message[0] == "failed":
            why = message[1]
        elif not ready:
            why = f"did not build its solvers within {self._start_timeout_s:g} s"
        else:
            process.join(1.0)
            why = _describe_exit(process.exitcode)
        self._kill(slot)
        if self._closing.is_set():
            return False  # Stopped by close(), not a failure worth a log line.
        log.error("solver worker %d (pid %s) failed to start: %s", slot.index, process.pid, why)
        return False

    def _take(self, slot: _Slot) -> _Pending | object | None:
        """The next task; None when closing; ``_DEAD`` when the idle worker has died or
        stopped answering. A worker not heard for a while takes no task meanwhile."""
        with self._cond:
            while True:
                while not self._waiting and not self._closing.is_set():
                    if self._died_idle(slot) or self._stalled_idle(slot):
                        return _DEAD
                    self._cond.wait(IDLE_CHECK_S)
                if self._closing.is_set():
                    return None
                if self._died_idle(slot) or self._stalled_idle(slot):
                    return _DEAD  # Checked before a task is taken: it waits for the next one.
                if self._silent(slot):
                    self._cond.wait(IDLE_CHECK_S)  # Another worker takes it, or this one wakes.
                    continue
                pending = self._waiting.popleft()
                if pending.stalls or pending.future.set_running_or_notify_cancel():
                    pending.started = time.monotonic()
                    slot.state, slot.task_id = "busy", pending.id
                    return pending

    def _died_idle(self, slot: _Slot) -> bool:
        """True (and the slot marked for a new worker) if its idle worker has exited."""
        process = slot.process
        if process is None or wait([process.sentinel], 0) == []:
            return False
        log.warning(
            "solver worker %d %s while idle; starting a new one",
            slot.index,
            _describe_exit(process.exitcode),
        )
        slot.state, slot.task_id = "starting", None
        slot.restarts += 1
        self._on_restart("crashed")
        return True

    def _silent(self, slot: _Slot) -> bool:
        """Not heard for ``heartbeat.STALE_S``: hand it no task."""
        return slot.heartbeat.stale()

    def _stalled_idle(self, slot: _Slot) -> bool:
        """True (and the slot marked for a new worker) if its idle worker stopped answering."""
        if slot.conn is None or not hear(slot.conn, slot.heartbeat):
            return False  # A broken pipe is a death: _died_idle's, once its sentinel says so.
        if not slot.heartbeat.stopped():
            return False
        why = f"stopped answering while idle ({silence_words(slot.heartbeat)})"
        log.warning("solver worker %d (pid %s) %s; starting a new one", slot.index, slot.pid, why)
        slot.state, slot.task_id, slot.note = "starting", None, why
        slot.restarts += 1
        self._on_restart("stalled")
        return True

    def _answer(
        self, conn: Connection, process: Any, task: SolveTask, heartbeat: Heartbeat
    ) -> tuple[Any, list, bool]:
        """The worker's answer, what woke the wait (``[]``: a deadline passed), and whether
        the worker stopped answering (its heartbeat silent).

        The kill time moves on by :func:`build_allowance_s` of the builds announced; a
        worker silent for ``heartbeat.TIMEOUT_S`` is given up on before it.
        """
        kill_at = time.monotonic() + task.max_wall_s + self._kill_grace_s
        announced: list[float | None] = []
        while True:
            deadline = kill_at + build_allowance_s(announced)
            timeout = min(deadline, heartbeat.timeout_at()) - time.monotonic()
            ready = wait([conn, process.sentinel], timeout=max(0.0, timeout))
            if process.sentinel in ready and conn not in ready:
                return None, ready, False
            if conn not in ready:
                if time.monotonic() >= deadline or heartbeat.stopped():
                    return None, [], heartbeat.stale()
                continue
            message = conn.recv()
            heartbeat.heard()
            if message[1] == "building":
                announced.append(message[2])
            elif message[1] != "heartbeat":
                return message, ready, False

    def _execute(self, slot: _Slot, pending: _Pending) -> None:
        task = pending.task
        # Local references: close() may clear the slot from another thread meanwhile.
        process, conn = slot.process, slot.conn
        assert process is not None and conn is not None
        queue_ms = ((pending.started or pending.submitted) - pending.submitted) * 1e3
        message: Any = None
        ready: list = []
        stalled = False
        try:
            conn.send((pending.id, task.kind, task.payload, task.max_wall_s, dict(task.terrains)))
            message, ready, stalled = self._answer(conn, process, task, slot.heartbeat)
        except (EOFError, OSError):
            message, ready = None, [process.sentinel]

        if message is not None:
            self._deliver(slot, pending, message, queue_ms)
            return
        if self._closing.is_set():
            self._replace(
                slot,
                pending,
                "closing",
                PoolClosed(
                    "the service stopped while this plan was being computed: back to the queue"
                ),
            )
            return
        if stalled:
            self._retry_stalled(slot, pending)
            return
        if not ready:
            self._replace(
                slot,
                pending,
                "deadline",
                DeadlineExceeded(
                    f"the plan did not finish within its deadline of {task.max_wall_s:g} s "
                    f"(+{self._kill_grace_s:g} s grace); its worker was stopped and replaced. "
                    "Give a longer deadline_s or fewer nodes"
                ),
            )
            return
        process.join(1.0)
        how = _describe_exit(process.exitcode)
        self._replace(
            slot,
            pending,
            "crashed",
            WorkerCrashed(
                f"the solver worker {how} while planning this request; it has been replaced. "
                "Submit the request again"
            ),
        )

    def _deliver(self, slot: _Slot, pending: _Pending, message: tuple, queue_ms: float) -> None:
        _, kind, body, solve_ms = message
        with self._cond:
            slot.state, slot.task_id = "idle", None
            self._cond.notify_all()
        if kind == "ok":
            slot.plans_solved += 1
            self._mean_solve_s = 0.8 * self._mean_solve_s + 0.2 * solve_ms / 1e3
            pending.future.set_result(SolveOutcome(body, solve_ms, queue_ms, slot.pid))
        elif kind == "scenario":
            pending.future.set_exception(
                ScenarioRejected(
                    str(body.get("loc") or "request"),
                    str(body.get("message")),
                    body.get("value"),
                    body.get("limit"),
                )
            )
        else:
            log.error("planner error in worker %s: %s", slot.pid, body)
            pending.future.set_exception(
                PlannerFailed(
                    "the planner failed on this request (a bug, logged by the service); "
                    "try other values or report it"
                )
            )

    def _retry_stalled(self, slot: _Slot, pending: _Pending) -> None:
        """Its worker stopped answering: killed and replaced, and the task handed to the
        next worker, at the head of the queue; the second time, it fails."""
        silence = silence_words(slot.heartbeat)
        pending.stalls += 1
        if pending.stalls > RETRIES:
            error = WorkerStalled(
                f"the solver worker stopped answering ({silence}) while planning this "
                "request, as did the one it was retried on; both were replaced. Submit it "
                "again in a moment"
            )
            self._replace(slot, pending, "stalled", error)
            return
        log.warning(
            "solver worker %d (pid %s) stopped answering (%s) while planning: killed and "
            "replaced, its plan retried",
            slot.index,
            slot.pid,
            silence,
        )
        self._kill(slot)
        with self._cond:
            slot.state, slot.task_id = "starting", None
            slot.restarts += 1
            slot.note = f"stopped answering ({silence}) while planning"
            pending.started = None
            self._waiting.appendleft(pending)
            self._cond.notify_all()
        self._on_restart("stalled")

    def _replace(self, slot: _Slot, pending: _Pending, reason: str, error: PoolError) -> None:
        log.warning("solver worker %d (pid %s): %s", slot.index, slot.pid, error)
        self._kill(slot)
        with self._cond:
            slot.state, slot.task_id = "starting", None
            if reason != "closing":
                slot.restarts += 1
                slot.note = str(error).split(";")[0]
        if reason != "closing":
            self._on_restart(reason)
        if not pending.future.done():
            pending.future.set_exception(error)

    def _kill(self, slot: _Slot) -> None:
        process, conn = slot.process, slot.conn
        slot.process, slot.conn = None, None
        if process is not None and process.is_alive():
            process.kill()
        if process is not None:
            process.join(5.0)
        if conn is not None:
            conn.close()

    def _stop(self, slot: _Slot) -> None:
        """Ask an idle worker to exit; kill it if it does not."""
        if slot.conn is not None and slot.process is not None and slot.process.is_alive():
            try:
                slot.conn.send(None)
                slot.process.join(2.0)
            except (OSError, BrokenPipeError):
                pass
        self._kill(slot)
