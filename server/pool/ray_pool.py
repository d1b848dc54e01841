"""``RayPool``: solver actors on a Ray cluster, one thread in the service watching each.

It is the process pool with another kind of worker: the slots, the bounded
queue, ``submit``/``cancel``/``status`` and the reading of answers are
``ProcessPool``'s; a slot's worker is a Ray actor (``server.pool.ray_actor``),
a warm planner on whichever node has a free CPU. What differs is what a worker's
death means: Ray restarts a dead actor itself (``max_restarts``), and a task whose
actor died is sent once more to the restarted actor before it fails with
``WorkerCrashed``. A task past ``max_wall_s + kill_grace_s`` (plus its builds'
allowance) fails with ``DeadlineExceeded`` and its actor is killed and restarted.

The head is watched (``server.pool.ray_head``): when its GCS stops taking
connections the pool says so (``/readyz`` and every new plan a 503 naming it), gives
what ran back to the queue (``HeadLost``), and rejoins: ``ray.shutdown`` and
``ray.init`` again, a new local Ray for a service that started its own, the same
``FIREDROP_RAY_ADDRESS`` (tried until it answers) for a cluster; then new actors.

Ray is imported when the pool starts, so a service without the ``ray`` extra runs
the process pool as before and says what to install if asked for this one.
"""

from __future__ import annotations

import asyncio
import logging
import threading
import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

from server.pool.base import (
    DeadlineExceeded,
    HeadLost,
    PoolBroken,
    PoolClosed,
    PoolError,
    PoolStatus,
    SolveTask,
    WorkerCrashed,
)
from server.pool.processes import ProcessPool, _Pending, _Slot, build_allowance_s
from server.pool.ray_head import HeadWatch, gcs_address, reachable

log = logging.getLogger("firedrop.pool")

RAY_MISSING = (
    "FIREDROP_POOL=ray needs Ray, which this install lacks: pip install 'firedrop[ray]' "
    "(or unset FIREDROP_POOL to solve in local worker processes)"
)
ATTEMPTS = 2
"""A task whose actor dies is run once more on the restarted actor, then fails."""
START_TIMEOUT_S = 300.0
"""An actor's start: placed on a node, Ray and the planner imported, the solvers built.
Minutes, not seconds: on a loaded machine an actor shares its cores with Ray's daemons
and the other actors' warm-ups, and an actor that runs out of this time is killed."""
BOARD_TIMEOUT_S = 2.0
"""How long the pool waits for the board of builds when a task's kill time comes."""


def import_ray() -> Any:
    """The ``ray`` module, or ``PoolBroken`` with what to install."""
    try:
        import ray
    except ImportError:
        raise PoolBroken(RAY_MISSING) from None
    return ray


@dataclass
class _ActorSlot(_Slot):
    """A slot whose ``process`` is an actor handle; ``pid`` is the actor's on its node."""

    host: str | None = None


class RayPool(ProcessPool):
    """Solver workers as Ray actors; implements ``SolverPool``.

    Parameters are ``ProcessPool``'s, and
    address
        The Ray cluster to join (``host:port`` of the head, or ``ray://host:10001``);
        None starts a Ray of ``size`` CPUs inside the service (``ray.init``).
    """

    def __init__(
        self,
        size: int,
        queue_limit: int,
        kill_grace_s: float = 3.0,
        start_timeout_s: float = START_TIMEOUT_S,
        on_restart: Callable[[str], None] | None = None,
        address: str | None = None,
    ):
        super().__init__(size, queue_limit, kill_grace_s, start_timeout_s, on_restart)
        self._slots: list[_ActorSlot] = [_ActorSlot(i) for i in range(size)]  # type: ignore[assignment]
        self._address = address
        self._ray: Any = None
        self._actor_class: Any = None
        self._board: Any = None
        self._board_name = ""
        self._owns_ray = False
        self._disconnected = False
        self._unavailable: str | None = None
        self._joined = threading.Event()
        """Set while Ray is joined; cleared while the pool rejoins a lost head."""

    async def start(self) -> None:
        """Join (or start) Ray, then start the slots; a failure leaves the pool broken, said why."""
        try:
            await asyncio.to_thread(self._connect)
        except PoolBroken as exc:
            self._unavailable = str(exc)
            log.error("solver pool unavailable: %s", exc)
            for slot in self._slots:
                slot.tried_once, slot.state = True, "failed"
            return
        self._joined.set()
        await super().start()
        self._watch_head()

    def submit(self, task: SolveTask) -> str:
        if self._unavailable:
            raise PoolBroken(self._unavailable)
        return super().submit(task)

    def status(self) -> PoolStatus:
        status = super().status()
        if self._unavailable:
            return replace(status, ready=False, detail=self._unavailable)
        return status

    async def close(self, timeout_s: float = 10.0) -> None:
        await super().close(timeout_s)
        await asyncio.to_thread(self._disconnect)

    def _abandon(self, slot: _Slot) -> None:
        # The slot's wait for the answer ends with RayActorError: "closing".
        if slot.process is not None and self._ray is not None:
            self._ray.kill(slot.process, no_restart=True)

    # Ray itself.

    def _connect(self) -> None:
        ray = import_ray()
        from server.pool.ray_actor import BuildBoard, SolverActor

        if not ray.is_initialized():
            where = self._address or "local"
            options: dict[str, Any] = {"namespace": "firedrop", "log_to_driver": False}
            if where == "local":
                options |= {"num_cpus": self._size, "include_dashboard": False}
            try:
                ray.init(address=where, **options)
            except Exception as exc:  # Ray raises ConnectionError, ValueError, RuntimeError...
                raise PoolBroken(
                    f"cannot join the Ray cluster at FIREDROP_RAY_ADDRESS={where}: {exc}. Give "
                    "the head's host:port (`ray start --head` prints it), or unset it for a "
                    "local Ray"
                ) from None
            self._owns_ray = True
        self._ray = ray
        # Restarts are unlimited, as the process pool replaces workers forever; the pool
        # retries a task itself (once), so Ray's own task retries are off.
        self._actor_class = ray.remote(SolverActor).options(
            num_cpus=1, max_restarts=-1, max_task_retries=0
        )
        self._board_name = f"firedrop-builds-{uuid.uuid4().hex}"
        self._board = ray.remote(BuildBoard).options(num_cpus=0, name=self._board_name).remote()

    def _disconnect(self) -> None:
        # Once: a stopping service closes the pool, then its lifespan does again.
        if self._ray is None or self._disconnected:
            return
        self._disconnected = True
        if self._board is not None:
            self._ray.kill(self._board)
        if self._owns_ray:
            self._ray.shutdown()

    # The head: watched, and rejoined when lost.

    def _watch_head(self) -> None:
        HeadWatch(lambda: gcs_address(self._ray), self._head_lost, self._closing).start()

    def _head_lost(self, address: str) -> None:
        """The head's GCS stopped answering: say so, rejoin (in the watch's thread, which
        outlives the local Ray it starts)."""
        local = self._address is None
        where = "the service's own local Ray" if local else f"FIREDROP_RAY_ADDRESS={self._address}"
        then = "restarted its local Ray" if local else "rejoined the cluster's head"
        self._unavailable = (
            f"the Ray head ({where}, GCS {address}) stopped answering at "
            f"{time.strftime('%H:%M:%S')}: plans are refused until the service has {then} "
            "(seconds; plans that were running go back to the queue)"
        )
        log.error("solver pool: %s", self._unavailable)
        self._joined.clear()
        try:
            self._ray.shutdown()  # A local Ray's processes end with it, the actors too.
        except Exception as exc:  # noqa: BLE001 - a half-gone Ray: join anew all the same
            log.warning("ray.shutdown after the head was lost: %s", exc)
        with self._cond:
            for slot in self._slots:
                slot.process, slot.pid = None, None
                if slot.state == "idle":
                    slot.state = "starting"
            self._cond.notify_all()
        backoff = 1.0
        while not self._closing.is_set():
            try:
                self._connect()
                break
            except PoolBroken as exc:
                log.warning("solver pool: %s; trying again in %.0f s", exc, backoff)
                self._closing.wait(backoff)
                backoff = min(backoff * 2, 30.0)
        if self._closing.is_set():
            return
        log.warning("solver pool: Ray joined again (%s); starting the actors", where)
        self._unavailable = None
        self._joined.set()

    def _head_gone(self) -> bool:
        if self._unavailable or not self._joined.is_set():
            return True
        address = gcs_address(self._ray)
        return address is not None and not reachable(address)

    # The slot's worker: an actor instead of a process.

    def _worker_alive(self, slot: _Slot) -> bool:
        return slot.process is not None and slot.state in ("idle", "busy")

    @staticmethod
    def _live_state(slot: _Slot) -> str:
        return slot.state

    def _died_idle(self, slot: _Slot) -> bool:
        # Ray restarts an idle actor that died; the ping before its next task waits for it.
        # An actor dropped with a lost head (no handle) is replaced before it takes a task.
        return slot.process is None

    def _silent(self, slot: _Slot) -> bool:
        return False  # An actor sends no heartbeat: its ping and its task's deadline watch it.

    def _stalled_idle(self, slot: _Slot) -> bool:
        return False

    def _spawn(self, slot: _Slot) -> bool:
        """The slot's actor (:meth:`_spawn_actor`) once Ray is joined; False, to be tried
        again, if Ray went away under the call."""
        while not self._joined.wait(0.5):
            if self._closing.is_set():
                return False
        try:
            return self._spawn_actor(slot)
        except Exception as exc:  # noqa: BLE001 - Ray shut down under the call (head lost)
            if not self._head_gone():
                raise
            log.warning("solver actor %d: not started, the Ray head is gone (%s)", slot.index, exc)
            with self._cond:
                slot.process, slot.tried_once, slot.state = None, True, "failed"
            return False

    def _spawn_actor(self, slot: _Slot) -> bool:
        """Create the slot's actor (or wait for Ray's restart of it) until it has its solvers."""
        with self._cond:
            slot.state, slot.task_id = "starting", None
        if slot.process is None:
            slot.process = self._actor_class.remote(self._board_name)
        why = self._ping(slot)
        with self._cond:
            slot.tried_once = True
            slot.state = "failed" if why else "idle"
            self._cond.notify_all()
        if why is None:
            log.info("solver actor %d (pid %s on %s) ready", slot.index, slot.pid, slot.host)  # type: ignore[attr-defined]
            return True
        self._kill(slot)
        if not self._closing.is_set():
            log.error("solver actor %d failed to start: %s", slot.index, why)
        return False

    def _ping(self, slot: _Slot) -> str | None:
        """Wait until the actor answers (built, or restarted by Ray); None, or why it did not."""
        ray = self._ray
        # Retried without end: a call to an actor Ray is restarting fails at once otherwise;
        # an actor that is dead for good still raises ActorDiedError.
        ping = slot.process.ready.options(max_task_retries=-1).remote()
        try:
            pid, host, _ = ray.get(ping, timeout=self._start_timeout_s)
        except ray.exceptions.GetTimeoutError:
            return (
                f"did not build its solvers within {self._start_timeout_s:g} s (is there a "
                "free CPU in the Ray cluster? FIREDROP_WORKERS actors need as many)"
            )
        except ray.exceptions.RayError as exc:
            return str(exc).strip().splitlines()[0]
        slot.pid, slot.host = pid, host  # type: ignore[attr-defined]
        return None

    def _kill(self, slot: _Slot) -> None:
        """Kill the actor for good (the pool is closing or the actor cannot start)."""
        actor, slot.process = slot.process, None
        if actor is not None and self._ray is not None:
            self._ray.kill(actor, no_restart=True)

    def _stop(self, slot: _Slot) -> None:
        self._kill(slot)

    # One task.

    def _execute(self, slot: _Slot, pending: _Pending) -> None:
        try:
            self._execute_on_actor(slot, pending)
        except Exception:
            if not self._head_gone():
                raise
            self._fail(slot, pending, HeadLost("the Ray head went away"))

    def _execute_on_actor(self, slot: _Slot, pending: _Pending) -> None:
        queue_ms = ((pending.started or pending.submitted) - pending.submitted) * 1e3
        for attempt in range(1, ATTEMPTS + 1):
            outcome = self._attempt(slot, pending)
            if isinstance(outcome, tuple):
                self._deliver(slot, pending, outcome, queue_ms)
                return
            if outcome == "closing" or self._closing.is_set():
                self._fail(
                    slot,
                    pending,
                    PoolClosed(
                        "the service stopped while this plan was being computed: back to the queue"
                    ),
                )
                return
            if outcome == "deadline":
                self._restart(slot, "deadline")
                self._fail(
                    slot,
                    pending,
                    DeadlineExceeded(
                        "the plan did not finish within its deadline of "
                        f"{pending.task.max_wall_s:g} s (+{self._kill_grace_s:g} s grace); its "
                        "worker was stopped and replaced. Give a longer deadline_s or fewer nodes"
                    ),
                )
                return
            log.warning(
                "solver actor %d (pid %s) died planning task %s (attempt %d of %d)",
                slot.index,
                slot.pid or "?",
                pending.id,
                attempt,
                ATTEMPTS,
            )
            slot.restarts += 1
            slot.pid = None  # Ray restarts it; the next ping learns the new pid.
            self._on_restart("crashed")
        self._fail(
            slot,
            pending,
            WorkerCrashed(
                "the solver worker died while planning this request, and again when it was "
                f"retried on its restarted actor ({ATTEMPTS} attempts); it has been restarted. "
                "Submit the request again, or try other values if it keeps failing"
            ),
        )

    def _attempt(self, slot: _Slot, pending: _Pending) -> tuple | str:
        """The actor's answer, or "died", "deadline" or "closing"."""
        ray, task = self._ray, pending.task
        known = slot.pid
        if self._ping(slot) is not None:
            return "died"
        if known is not None and slot.pid != known:
            # Ray restarted it while it was idle: count it as the process pool does.
            slot.restarts += 1
            self._on_restart("crashed")
        actor = slot.process
        answer = actor.solve.remote(
            pending.id, task.kind, task.payload, task.max_wall_s, dict(task.terrains)
        )
        kill_at = first_kill_at = time.monotonic() + task.max_wall_s + self._kill_grace_s
        announced: list[float | None] = []
        while True:
            done, _ = ray.wait([answer], timeout=max(0.0, kill_at - time.monotonic()))
            if done:
                return self._read(answer)
            # The kill time: asked of the board only when it comes (builds are rare).
            try:
                announced = ray.get(self._board.builds.remote(pending.id), timeout=BOARD_TIMEOUT_S)
            except ray.exceptions.RayError:
                pass  # Without the board, the builds already heard of still count.
            kill_at = first_kill_at + build_allowance_s(announced)
            if time.monotonic() >= kill_at:
                self._board.forget.remote(pending.id)
                return "deadline"

    def _read(self, answer: Any) -> tuple | str:
        ray = self._ray
        try:
            return ray.get(answer)
        except ray.exceptions.RayActorError:
            return "closing" if self._closing.is_set() else "died"
        except ray.exceptions.RayError as exc:
            # The actor lives but its method failed (an answer Ray could not ship): a bug.
            return ("", "error", f"{type(exc).__name__}: {exc}", 0.0)

    def _restart(self, slot: _Slot, reason: str) -> None:
        """Kill the actor and let Ray restart it; the slot waits for it before its next task."""
        log.warning("solver actor %d (pid %s): restarting it (%s)", slot.index, slot.pid, reason)
        if slot.process is not None:
            self._ray.kill(slot.process, no_restart=False)
        with self._cond:
            slot.restarts += 1
        self._on_restart(reason)

    def _fail(self, slot: _Slot, pending: _Pending, error: PoolError) -> None:
        if isinstance(error, WorkerCrashed) and self._head_gone():
            # Not the plan's doing: its actor went with the head. Back to the queue.
            error = HeadLost(f"the Ray head went away while plan task {pending.id} ran")
        with self._cond:
            slot.state, slot.task_id = "starting", None
        if not pending.future.done():
            pending.future.set_exception(error)
