"""The Monte Carlo flight: every sampled flight at once, open or closed loop, over the plan's grid.

Columns (:mod:`planner.risk.columns`) are flights: a sample of the draws with a
release trigger (the clock, the predicted impact, or never: the stuck
payload). The loop runs over time steps only; every operation inside acts on
all columns (numpy, no loop over samples). Until the trigger is armed
(:data:`planner.sim.trigger.ARM_S` before the planned release; the clock
never fires earlier) the columns of one sample fly the same flight, so that
part is flown once per sample and the columns split from it.

Per step: the air (planned wind + mean-wind error + Dryden gusts), the
command (the plan's, or the tracker's from the noisy estimate), the mean 1/m
of the release law, one RK4 step of :mod:`planner.sim.plane`, then the
payload: caught at its release time (the vehicle's state interpolated
there), and for a gradual release each step's outflow landed as a parcel
(ideal ballistics from the step's mean state) for the centroid. Clearance is
eq. 18 with the terrain extended across the track, h = p_z - (x_T . r) p_x -
(y_T . r) p_y, checked at every step boundary.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from planner.risk import compiled
from planner.risk.columns import IMPACT, MEASURED_ROWS, STUCK, TIME, Columns
from planner.risk.draws import Draws
from planner.risk.recovery import grid_clearance, level_off
from planner.sim.grid import StepGrid
from planner.sim.mass import ReleaseLaw
from planner.sim.payload_flight import Release, ideal_landing
from planner.sim.plane import Command
from planner.sim.tracker import Gains
from planner.sim.trigger import ARM_S, WINDOW_S, crossing_time, predicted_impact
from planner.sim.truth import initial_state, step


@dataclass(frozen=True)
class Tracking:
    """The closed loop: the nominal flight it tracks and its gains.

    nominal : (M+1, 5) in-plane states at the step boundaries; nominal_u : (2, M);
    nominal_mass : (M,) kg; gains : the tracker's; aim_px : the trigger's aim.
    """

    nominal: np.ndarray
    nominal_u: np.ndarray
    nominal_mass: np.ndarray
    gains: Gains
    aim_px: float
    thrust_limit: float


@dataclass
class Flights:
    """What became of each column.

    release : the payload's release state; release_time : (C,) s;
    min_clearance : (C,) over [0, t_f] (m); centroid_along, centroid_across :
    (C,) the mass-weighted landing of a gradual release (nan otherwise);
    stuck_crash : (C,) a stuck column hit the terrain before it was safe;
    clearance : (M+1+T, C) eq. 18 at every step boundary, then at the T steps of the
        pull-out's tail after t_f (the per-time band's input);
    path : (M+1, 9, C) the states at the step boundaries, when recorded;
    tail_times : (T,) the tail's step times after t_f (s).
    """

    release: Release
    release_time: np.ndarray
    min_clearance: np.ndarray
    centroid_along: np.ndarray
    centroid_across: np.ndarray
    stuck_crash: np.ndarray
    clearance: np.ndarray
    path: np.ndarray | None = None
    tail_times: np.ndarray | None = None

    @classmethod
    def concatenate(cls, parts: list[Flights]) -> Flights:
        """The columns of ``parts`` side by side, in order, as one flight's (of one grid;
        a shorter tail after t_f is held at its last clearance, as a safe flight's is)."""
        tails = [p.tail_times if p.tail_times is not None else np.zeros(0) for p in parts]
        longest = max(tails, key=len)
        held = [
            replace(p, clearance=_held(p.clearance, len(longest) - len(t)), tail_times=None)
            for p, t in zip(parts, tails, strict=True)
        ]
        return replace(_joined(held), tail_times=longest)

    def take(self, columns: np.ndarray | slice) -> Flights:
        """These columns only, in this order."""
        return replace(_taken(replace(self, tail_times=None), columns), tail_times=self.tail_times)


def _held(clearance: np.ndarray, rows: int) -> np.ndarray:
    """``clearance`` (K, C) with its last row repeated ``rows`` more times."""
    if rows <= 0:
        return clearance
    return np.concatenate([clearance, np.repeat(clearance[-1:], rows, axis=0)])


def _joined(parts: list) -> Any:
    """Dataclasses of per-column arrays (columns last) joined along their columns."""
    first = parts[0]
    if first is None:
        return None
    if isinstance(first, np.ndarray):
        return np.concatenate(parts, axis=-1)
    names = [f.name for f in fields(first)]
    return type(first)(**{n: _joined([getattr(p, n) for p in parts]) for n in names})


def _taken(value: Any, columns: np.ndarray | slice) -> Any:
    """A dataclass of per-column arrays (columns last) cut to ``columns``."""
    if value is None:
        return None
    if isinstance(value, np.ndarray):
        return value[..., columns]
    names = [f.name for f in fields(value)]
    return type(value)(**{n: _taken(getattr(value, n), columns) for n in names})


def fly(
    grid: StepGrid,
    law: ReleaseLaw,
    start: np.ndarray,
    draws: Draws,
    sample: np.ndarray,
    trigger: np.ndarray,
    tracking: Tracking | None = None,
    record: bool = False,
) -> Flights:
    """Fly the columns (``sample`` index into ``draws``, ``trigger`` per column) from the
    planned ``start`` (5,); ``tracking`` None is the open loop (the planned controls)."""
    shared = Columns(draws, np.arange(draws.samples), np.full(draws.samples, STUCK))
    z = start_state(grid, start, draws.thrust_scale)
    run = Run(grid, law, shared, z)
    path = [z] if record else None
    gusts = shared.air_at_steps(grid)
    # The clock fires at t_rel at the earliest, the predicted impact once armed.
    armed = grid.release_time - (ARM_S if (np.asarray(trigger) == IMPACT).any() else 0.0)
    split = max(int(np.searchsorted(grid.times, armed, side="right")) - 1, 0)
    _fly_steps(run, range(split), tracking, path, gusts)
    run = run.split(Columns(draws, np.asarray(sample), np.asarray(trigger)))
    if path is not None:
        path = [p[:, run.cols.sample] for p in path]
    _fly_steps(run, range(split, grid.steps), tracking, path, gusts)
    run.finish()
    return run.flights(path)


def start_state(grid: StepGrid, start: np.ndarray, thrust_scale: np.ndarray) -> np.ndarray:
    """The flights' state at the start (:func:`planner.sim.truth.initial_state`): the roll
    holds the planned crosswind, the motors give the plan's first total thrust."""
    first = float(math.hypot(grid.thrust_in_plane[0], grid.lateral_force[0]))
    return initial_state(
        start, thrust_scale * grid.crosswind_force, thrust_scale * first, len(thrust_scale)
    )


def fly_steps(run: Run, steps: range, tracking: Tracking | None, gusts: np.ndarray) -> None:
    """Steps ``steps`` of ``run``'s grid (a segment of a flight that re-plans between
    segments: :mod:`planner.replan.closed_loop`)."""
    _fly_steps(run, steps, tracking, None, gusts)


def _fly_steps(
    run: Run, steps: range, tracking: Tracking | None, path: list | None, gusts: np.ndarray
) -> None:
    """Steps ``steps`` of the grid; ``gusts`` (M, 3, samples) at the steps' starts: compiled
    where :func:`planner.risk.compiled.covers` the grid, else :func:`numpy_fly_steps`."""
    if compiled.covers(run.grid):
        compiled.fly_steps(run, steps, tracking, path, gusts)
    else:
        numpy_fly_steps(run, steps, tracking, path, gusts)


def numpy_fly_steps(
    run: Run, steps: range, tracking: Tracking | None, path: list | None, gusts: np.ndarray
) -> None:
    """The reference step loop (numpy over the columns, one step at a time); it flies
    every grid (a DEM, a wind profile, obstacles) and defines what the compiled one does."""
    grid, cols = run.grid, run.cols
    for k in steps:
        t0, h = float(grid.times[k]), float(grid.dt[k])
        air = cols.air_of(grid, gusts[k], run.z)
        if tracking is None:
            command = _planned(grid, k, cols.count)
        else:
            measured = cols.measured(run.z, k)
            command = _tracked(grid, tracking, k, measured, run.z[4])
            run.trigger(k, tracking.aim_px, measured)
        inverse_mass = run.law.inverse_mass(
            t0, h, run.release_time, cols.payload_mass, cols.vehicle_mass
        )
        z_next = step(run.z, h, command, cols.airframe, inverse_mass, air, grid.flown)
        run.advance(k, z_next)
        if path is not None:
            path.append(z_next)


class Run:
    """The working state of one flight of all columns: z, releases, clearances, parcels."""

    def __init__(self, grid: StepGrid, law: ReleaseLaw, cols: Columns, z: np.ndarray) -> None:
        self.grid, self.law, self.cols = grid, law, cols
        self.release_time = np.where(
            cols.trigger == TIME, grid.release_time + cols.release_delay, np.inf
        )
        self.z, self.z_prev = z, z
        self.caught = np.full((6, cols.count), np.nan)
        self.min_clearance = self.clearance(z)
        self.clearances = [self.min_clearance]  # at each step boundary so far
        self.aboard = cols.payload_mass.copy()
        self.parcels = np.zeros((3, cols.count))  # mass, mass x along, mass x across
        self.prediction = np.full(cols.count, -np.inf)

    def split(self, cols: Columns, source: np.ndarray | None = None) -> Run:
        """The columns ``cols`` from this shared run (nothing released yet): each takes
        the state so far of this run's column ``source`` (default: one column per sample,
        so its sample's)."""
        at = cols.sample if source is None else source
        run = Run(self.grid, self.law, cols, self.z[:, at])
        run.z_prev = self.z_prev[:, at]
        run.min_clearance = self.min_clearance[at]
        run.clearances = [c[at] for c in self.clearances]
        return run

    def clearance(self, z: np.ndarray) -> np.ndarray:
        return grid_clearance(self.grid, z)

    def trigger(self, k: int, aim: float, measured: np.ndarray) -> None:
        """The predicted-impact columns: fire at the crossing, the deadline at the latest."""
        g, cols = self.grid, self.cols
        t = float(g.times[k])
        armed = (cols.trigger == IMPACT) & np.isinf(self.release_time)
        if not armed.any() or t < g.release_time - ARM_S:
            return
        now = predicted_impact(measured, g.plane.rise, g.side_slope, g.ground)
        crossed = crossing_time(float(g.times[max(k - 1, 0)]), self.prediction, t, now, aim)
        late = t >= g.release_time + WINDOW_S
        fired = armed & (np.isfinite(crossed) | late | (now >= aim))
        fire_at = np.where(np.isfinite(crossed), crossed, t) + cols.release_delay
        self.release_time = np.where(fired, fire_at, self.release_time)
        self.prediction = now
        # A release before t (the delay shorter than the estimate's lag) left the vehicle
        # in the step just flown; catch it there (the vehicle's extra mass over that
        # fraction of a step is not undone).
        if k > 0:
            self._catch(float(g.times[k - 1]), t, self.z_prev, self.z)

    def advance(self, k: int, z_next: np.ndarray) -> None:
        t0, t1 = float(self.grid.times[k]), float(self.grid.times[k + 1])
        self._catch(t0, t1, self.z, z_next)
        if self.law.gradual:
            self._parcels(t1, self.z, z_next)
        clearance = self.clearance(z_next)
        self.clearances.append(clearance)
        self.min_clearance = np.minimum(self.min_clearance, clearance)
        self.z_prev, self.z = self.z, z_next

    def _catch(self, t0: float, t1: float, z0: np.ndarray, z1: np.ndarray) -> None:
        """The payload's release state, interpolated at the release time within [t0, t1)."""
        now = np.isnan(self.caught[0]) & (self.release_time < t1)
        if not now.any():
            return
        a = np.clip((self.release_time[now] - t0) / (t1 - t0), 0.0, 1.0)
        before, after = z0[MEASURED_ROWS][:, now], z1[MEASURED_ROWS][:, now]
        self.caught[:, now] = before + a * (after - before)

    def _parcels(self, t1: float, z0: np.ndarray, z1: np.ndarray) -> None:
        """Land this step's outflow from the step's mean state (the footprint's parcels)."""
        aboard = self.law.aboard(t1, self.release_time, self.cols.payload_mass)
        lost = self.aboard - aboard
        self.aboard = aboard
        if not (lost > 0.0).any():
            return
        mid = 0.5 * (z0[MEASURED_ROWS] + z1[MEASURED_ROWS])
        g = self.grid
        landing = ideal_landing(Release(*mid), g.plane.rise, g.side_slope, g.ground)
        self.parcels += lost * np.array([np.ones_like(lost), landing.along, landing.across])

    def finish(self) -> None:
        """A release not caught by t_f (a late trigger) leaves at t_f."""
        late = np.isnan(self.caught[0]) & (self.cols.trigger != STUCK)
        self.caught[:, late] = self.z[MEASURED_ROWS][:, late]
        self.release_time[late & (self.release_time > self.grid.final_time)] = self.grid.final_time

    def flights(self, path: list | None = None) -> Flights:
        """What became of each column, once :meth:`finish` has run, the pull-out's tail
        after t_f included (:func:`planner.risk.recovery.level_off`; ``path``: the recorded
        states, if any)."""
        g = self.grid
        aboard = self.law.aboard(g.final_time, self.release_time, self.cols.payload_mass)
        tail = (compiled.level_off if compiled.covers(g) else level_off)(
            g, self.cols, self.z, aboard, self.min_clearance
        )
        return Flights(
            release=Release(*self.caught),
            release_time=self.release_time,
            min_clearance=tail.min_clearance,
            centroid_along=self.centroid(1),
            centroid_across=self.centroid(2),
            stuck_crash=(self.cols.trigger == STUCK) & tail.touched,
            clearance=np.concatenate([np.stack(self.clearances), tail.clearance]),
            path=None if path is None else np.stack(path),
            tail_times=tail.times,
        )

    def centroid(self, row: int) -> np.ndarray:
        """The parcels' mass-weighted landing along (row 1) or across (row 2); nan if none."""
        mass = self.parcels[0]
        safe = np.where(mass > 0.0, mass, 1.0)
        return np.where(mass > 0.0, self.parcels[row] / safe, np.nan)


def _planned(grid: StepGrid, k: int, count: int) -> Command:
    """The open loop: the plan's control of the step, the roll on the planned crosswind."""
    f_y = float(grid.lateral_force[k])
    total = math.hypot(float(grid.thrust_in_plane[k]), f_y)
    return Command(np.full(count, grid.theta_ref[k]), np.full(count, total), np.full(count, f_y))


def _tracked(
    grid: StepGrid, tracking: Tracking, k: int, measured: np.ndarray, pitch: np.ndarray
) -> Command:
    """The tracker's command, clipped to the limits: |theta_ref| <= pi/2 and the total
    thrust within the flight stack's floor and the usable thrust."""
    error = np.vstack([measured[:4], pitch]) - tracking.nominal[k][:, None]
    u = tracking.nominal_u[:, k : k + 1] - tracking.gains.in_plane[k] @ error
    theta_ref = np.clip(u[0], -0.5 * math.pi, 0.5 * math.pi)
    usable = tracking.thrust_limit
    in_plane = np.clip(u[1], 0.0, usable)
    g = tracking.gains
    across = tracking.nominal_mass[k] * (g.lateral_kp * measured[4] + g.lateral_kd * measured[5])
    f_y = np.clip(grid.lateral_force[k] - across, -usable, usable)
    total = np.clip(np.hypot(in_plane, f_y), min(grid.min_thrust, usable), usable)
    return Command(theta_ref, total, f_y)
