"""Re-planning from the measured state, with the planner, up to the release.

``planner.Planner().replan_lean(previous, {"state": ...})`` keeps the plan's heading
and solves warm from the previous solution (milliseconds once the planner has
built its problems: :meth:`Replanner.warm` re-plans from the plan's start, fully
and lean, before the flight); the loop adopts its ``flight_dict``, the
plan's setpoints without its re-flight or report (``planner.replan.lean``). The new
plan's time starts at the measured state; the executor maps its clock onto it from
the time that state was measured. A re-plan that is not optimal leaves the current plan in force;
re-plans stop ``stop_before_release_s`` before the release, where the
predicted-impact trigger takes over, and after one the planner refuses (the
vehicle past the release point).

:class:`Replanner` solves in this process, between two setpoints; a solve
holds the GIL, and on a loaded machine a re-plan takes a few hundred
milliseconds instead of ten, so the stream would stall. :class:`ReplanWorker`
runs the same :class:`Replanner` in a child process and hands back its plans
when they are done; the executor never waits for one. It is the default.

A plan over a DEM re-plans over it: both take the DEM's GeoTIFF (:class:`DemFile`, the
bytes and the heights' datum, as the service hands a worker its DEM) under the plan's
``site.dem_id``.
"""

from __future__ import annotations

import multiprocessing
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

STOP_BEFORE_RELEASE_S = 0.6
"""No re-plan this close to the release: the predicted-impact trigger has it (armed 0.5 s
before) and a plan moved now would move the aim under it."""


@dataclass(frozen=True)
class DemFile:
    """A DEM's GeoTIFF and its heights' datum, for a plan over it (``plan.site``)."""

    tiff: bytes
    vertical_datum: str


def read_dems(files: dict[str, DemFile] | None) -> dict[str, Any]:
    """The DEMs of ``files`` read and checked (``planner.read_dem``), by id."""
    from planner import read_dem

    return {
        dem_id: read_dem(file.tiff, vertical_datum=file.vertical_datum)  # type: ignore[arg-type]
        for dem_id, file in (files or {}).items()
    }


@dataclass
class Replan:
    """One re-plan: when (flight time), from what, and what came of it."""

    at_s: float
    position_m: list[float]
    velocity_mps: list[float]
    pitch_rad: float
    status: str = "error"
    solve_ms: float = 0.0
    release_time_s: float | None = None
    reason: str | None = None

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


@dataclass
class Replanner:
    """Re-plans at ``rate_hz`` with ``planner`` (a ``planner.Planner``); 0 Hz: never."""

    planner: Any
    rate_hz: float
    max_wall_s: float = 0.2
    stop_before_release_s: float = STOP_BEFORE_RELEASE_S
    last_at: float = -np.inf
    history: list[Replan] = field(default_factory=list)
    stopped: str | None = None
    previous: Any = None
    dems: dict[str, Any] = field(default_factory=dict)
    """The plan's DEM (``planner.terrain.dem.Dem``) by id, when it flies over one."""
    _ready: tuple[dict[str, Any], float] | None = None

    def begin_warm(self, plan: dict[str, Any]) -> None:
        """:meth:`warm`, here and now (the child process's :class:`ReplanWorker` does it
        meanwhile)."""
        self.warm(plan)

    def end_warm(self) -> None:
        """Nothing to wait for: :meth:`begin_warm` has done it."""

    def warm(self, plan: dict[str, Any]) -> None:
        """Build what re-plans need: one re-plan from the plan's start, then one as the
        loop's are (lean, its setpoints sampled), which builds the plan's problem, its warm
        solver and the dense trajectory's kernel; a new flight's history starts empty.

        Not ``Planner.warm_up``: every release model's problems and the Monte Carlo's
        kernels, which a flight's re-plans never use (seconds of a core before each flight,
        more on a machine whose numba cache is empty)."""
        self.history, self.stopped, self.last_at, self._ready = [], None, -np.inf, None
        first = plan["trajectory"][0]
        state = {k: first[k] for k in ("position_m", "velocity_mps", "pitch_rad")}
        self.previous = self.planner.replan(plan, {"state": state}, max_wall_s=5.0, dems=self.dems)
        lean = self.planner.replan_lean(
            self.previous, {"state": state}, max_wall_s=5.0, dems=self.dems
        )
        if lean.status == "optimal":
            lean.flight_dict()

    def due(self, flight_s: float, plan_t: float, release_time: float) -> bool:
        if self.rate_hz <= 0 or self.stopped is not None:
            return False
        if plan_t >= release_time - self.stop_before_release_s:
            self.stopped = "release near"
            return False
        return flight_s - self.last_at >= 1.0 / self.rate_hz

    def submit(self, flight_s: float, state: dict[str, Any], measured_at: float) -> None:
        """Re-plan from ``state`` (measured at ``measured_at``); :meth:`poll` hands it back."""
        self.last_at = flight_s
        plan, record = self.solve(flight_s, state)
        self.history.append(record)
        if plan is not None:
            self._ready = (plan, measured_at)

    def poll(self) -> tuple[dict[str, Any], float] | None:
        """A new plan and the time its state was measured, once (None: none new)."""
        ready, self._ready = self._ready, None
        return ready

    def solve(self, flight_s: float, state: dict[str, Any]) -> tuple[dict | None, Replan]:
        """The new plan's setpoints as the loop reads them (``LeanReplan.flight_dict``,
        the same numbers as the plan's dict; None: keep the current plan) and the record
        of the try."""
        from planner import ScenarioError

        record = Replan(flight_s, state["position_m"], state["velocity_mps"], state["pitch_rad"])
        started = time.perf_counter()
        try:
            # The lean re-plan: the solve and the setpoints the loop adopts; the rest of a
            # plan (re-flight, report) is never built here (planner.replan.lean).
            result = self.planner.replan_lean(
                self.previous, {"state": state}, max_wall_s=self.max_wall_s, dems=self.dems
            )
        except (ScenarioError, ValueError) as exc:
            record.reason, self.stopped, result = str(exc), "refused", None
        record.solve_ms = round((time.perf_counter() - started) * 1e3, 3)
        if result is None:
            return None, record
        record.status, record.reason = result.status, result.reason
        if result.status != "optimal":
            return None, record
        self.previous = result
        record.release_time_s = float(result.manoeuvre.release_time)
        return result.flight_dict(), record

    def close(self) -> None:
        """Nothing to stop in this process."""


class ReplanWorker:
    """:class:`Replanner` in a child process: :meth:`submit` never waits for the solve."""

    def __init__(
        self, rate_hz: float, max_wall_s: float = 0.2, dems: dict[str, DemFile] | None = None
    ) -> None:
        self.rate_hz, self.max_wall_s = rate_hz, max_wall_s
        self.history: list[Replan] = []
        self.stopped: str | None = None
        self.last_at = -np.inf
        self.busy_since: float | None = None
        context = multiprocessing.get_context("spawn")
        self._pipe, child = context.Pipe()
        self._process = context.Process(
            target=_serve, args=(child, rate_hz, max_wall_s, dems or {}), daemon=True
        )
        self._process.start()
        self._pending: dict[float, float] = {}

    def begin_warm(self, plan: dict[str, Any]) -> None:
        """Ask the child to warm up for a new flight; it does while the executor hears the
        vehicle. The last flight's history and any answer still on its way are dropped."""
        self.history, self.stopped, self.last_at = [], None, -np.inf
        self.busy_since, self._pending = None, {}
        self._pipe.send(("warm", plan))

    def end_warm(self) -> None:
        """Wait until the child is warm (before the flight, never in it)."""
        while True:
            try:
                message = self._pipe.recv()
            except (EOFError, OSError) as exc:
                message = ("error", f"it stopped ({exc})")
            if message[0] == "ready":
                return
            if message[0] == "error":
                raise RuntimeError(f"the re-planning process failed to warm up: {message[1]}")
            # A re-plan the last flight asked for and did not wait for: dropped.

    def warm(self, plan: dict[str, Any]) -> None:
        self.begin_warm(plan)
        self.end_warm()

    def due(self, flight_s: float, plan_t: float, release_time: float) -> bool:
        if self.rate_hz <= 0 or self.stopped is not None or self.busy_since is not None:
            return False
        if plan_t >= release_time - STOP_BEFORE_RELEASE_S:
            self.stopped = "release near"
            return False
        return flight_s - self.last_at >= 1.0 / self.rate_hz

    def submit(self, flight_s: float, state: dict[str, Any], measured_at: float) -> None:
        self.last_at, self.busy_since = flight_s, flight_s
        self._pending[flight_s] = measured_at
        self._pipe.send(("replan", flight_s, state))

    def poll(self) -> tuple[dict[str, Any], float] | None:
        if not self._pipe.poll():
            return None
        message = self._pipe.recv()
        if message[0] != "plan" or message[1] not in self._pending:
            return None
        _, flight_s, record, plan, stopped = message
        self.busy_since = None
        self.history.append(Replan(**record))
        self.stopped = self.stopped or stopped
        measured_at = self._pending.pop(flight_s)
        return None if plan is None or self.stopped == "release near" else (plan, measured_at)

    def close(self) -> None:
        if self._process.is_alive():
            try:
                self._pipe.send(("stop",))
            except OSError:
                pass
            self._process.join(5)
        if self._process.is_alive():
            self._process.terminate()


def _serve(pipe: Any, rate_hz: float, max_wall_s: float, dems: dict[str, DemFile]) -> None:
    """The child's loop: warm, then one re-plan per request, in order."""
    from planner import Planner

    replanner = Replanner(Planner(helper=False), rate_hz, max_wall_s)
    unread: str | None = None
    try:
        replanner.dems = read_dems(dems)
    except Exception as exc:  # noqa: BLE001 - said when the parent asks it to warm up
        unread = str(exc)
    while True:
        request = pipe.recv()
        if request[0] == "stop":
            return
        if request[0] == "warm":
            try:
                if unread is not None:
                    raise ValueError(f"the plan's DEM does not read: {unread}")
                replanner.warm(request[1])
                pipe.send(("ready", None))
            except Exception as exc:  # noqa: BLE001 - reported to the parent in words
                pipe.send(("error", str(exc)))
            continue
        _, flight_s, state = request
        plan, record = replanner.solve(flight_s, state)
        pipe.send(("plan", flight_s, record.to_dict(), plan, replanner.stopped))
