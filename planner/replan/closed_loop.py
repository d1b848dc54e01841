"""The closed loop that re-plans: the heavier closed-loop option (``risk.replan_hz``).

Each sampled flight is flown by the tracker of :mod:`planner.risk` as in the
plain closed loop, and every 1 / ``replan_hz`` seconds of the approach the
vehicle re-plans from its measured (noisy, biased) state with
:meth:`planner.Planner.replan_lean` (the manoeuvre alone: no re-flight, no
footprint), warm-started from the plan it flies, and the
tracker is rebuilt about the new plan (:mod:`planner.risk.reference`). It
stops re-planning when the predicted-impact trigger arms
(:data:`planner.sim.trigger.ARM_S` before the planned release), as a flight
stack hands the release to the trigger; a re-plan that fails keeps the plan
flown. The re-plan knows the measured state, not the wind error (no wind
estimator is modelled). The same samples are flown by the tracker alone, so
the two are compared on the very same vehicles, winds and gusts.

It is sample by sample (a re-plan is an NLP solve), so it costs a plan's
worth of solves per re-plan: off by default, and on far fewer samples than
the plain Monte Carlo.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from planner.compiled.budget import Budget
from planner.model.errors import ScenarioError
from planner.model.scenario import ReplanInputs, VehicleState
from planner.replan.lean import LeanReplan
from planner.report.manoeuvre import Manoeuvre
from planner.report.result import PlanResult
from planner.risk.assess import outcome_figures
from planner.risk.columns import IMPACT, STUCK, TIME, Columns
from planner.risk.draws import Draws
from planner.risk.montecarlo import (
    CLOSED_LOOP_STEPS,
    Outcomes,
    closed_loop_outcomes,
    draw_samples,
    landing_of,
    nominal_tracking,
)
from planner.risk.reference import first_step, reference_grid, reference_tracking
from planner.risk.simulate import Flights, Run, Tracking, fly_steps, start_state
from planner.risk.uncertainty import Uncertainty
from planner.sim.grid import StepGrid, step_grid
from planner.sim.mass import release_law
from planner.sim.tracker import TrackerWeights
from planner.sim.trigger import ARM_S

REPLAN_WALL_S = 0.5
"""IPOPT's wall time of one re-plan (a warm re-plan takes a few milliseconds)."""
REPLAN_COST_S = 0.1
SAMPLE_COST_S = 0.15
"""What one re-plan (solve, outcome, new tracker) and one sample's flight cost, for the
deadline: a few times what a quiet machine takes (bench/README.md), as a loaded one is
slower."""


class Replanner(Protocol):
    def replan_lean(
        self, previous: PlanResult | LeanReplan, request: ReplanInputs, max_wall_s: float = 5.0
    ) -> LeanReplan: ...


@dataclass(frozen=True)
class ReplanningRun:
    """The same samples flown re-planning and by the tracker alone (both triggers each)."""

    rate_hz: float
    samples: int
    replanning: Outcomes
    replanning_time_trigger: Outcomes
    tracker_only: Outcomes
    replans: int
    failed_replans: int
    wall_s: float


@dataclass
class _Flown:
    """One sample's flight so far: its run, the plan it tracks and that plan's tracker."""

    run: Run
    previous: PlanResult | LeanReplan
    plan: Manoeuvre
    tracking: Tracking
    replans: int = 0
    failed: int = 0


def replanning_monte_carlo(
    planner: Replanner,
    plan: PlanResult,
    uncertainty: Uncertainty,
    samples: int,
    seed: int,
    rate_hz: float,
    weights: TrackerWeights | None = None,
) -> ReplanningRun:
    """Fly ``samples`` draws of ``uncertainty`` (seed ``seed``) about the optimal ``plan``,
    re-planning at ``rate_hz`` during the approach."""
    if plan.manoeuvre is None:
        raise ValueError("a plan without a manoeuvre (not optimal) cannot be flown")
    if rate_hz <= 0.0:
        raise ValueError(f"rate_hz must be positive, not {rate_hz}")
    started = time.perf_counter()
    m, w = plan.manoeuvre, weights or TrackerWeights()
    draws = draw_samples(m, uncertainty, samples, np.random.default_rng(seed))
    grid = step_grid(m, CLOSED_LOOP_STEPS)
    tracking = nominal_tracking(m, w)
    gusts = Columns(draws, np.arange(samples), np.full(samples, STUCK)).air_at_steps(grid)
    flown = [
        _fly_sample(planner, plan, m, grid, tracking, draws, s, gusts, rate_hz, w)
        for s in range(samples)
    ]
    flights = by_trigger([f.run.flights() for f in flown])
    landing = landing_of(m, draws, uncertainty)
    tracker_impact, _ = closed_loop_outcomes(m, draws, uncertainty, tracking, w)
    stuck = flights.stuck_crash[-samples:]
    return ReplanningRun(
        rate_hz=rate_hz,
        samples=samples,
        replanning=landing.outcomes(
            "predicted_impact", flights, grid, slice(samples, 2 * samples), stuck
        ),
        replanning_time_trigger=landing.outcomes("time", flights, grid, slice(0, samples), stuck),
        tracker_only=tracker_impact,
        replans=sum(f.replans for f in flown),
        failed_replans=sum(f.failed for f in flown),
        wall_s=time.perf_counter() - started,
    )


def _fly_sample(
    planner: Replanner,
    previous: PlanResult,
    plan: Manoeuvre,
    grid: StepGrid,
    tracking: Tracking,
    draws: Draws,
    s: int,
    gusts: np.ndarray,
    rate_hz: float,
    weights: TrackerWeights,
) -> _Flown:
    """Sample ``s``: one column re-planning until the trigger arms, then its clock,
    predicted-impact and stuck-payload columns to the end."""
    cols = Columns(draws, np.array([s]), np.array([STUCK]))
    z = start_state(grid, plan.states[0], draws.thrust_scale[s : s + 1])
    flown = _Flown(Run(grid, release_law(plan), cols, z), previous, plan, tracking)
    k, t_next = 0, 1.0 / rate_hz
    while True:
        armed_at = flown.run.grid.release_time - ARM_S
        # A new plan may arm earlier than the step reached: never fly a step twice.
        stop = max(first_step(grid, min(t_next, armed_at)), k)
        fly_steps(flown.run, range(k, stop), flown.tracking, gusts)
        k = stop
        if t_next >= armed_at or k >= grid.steps:
            break
        _replan(planner, flown, k, weights)
        t_next += 1.0 / rate_hz
    triggers = Columns(draws, np.full(3, s), np.array([TIME, IMPACT, STUCK]))
    run = flown.run.split(triggers, source=np.zeros(3, int))
    fly_steps(run, range(k, grid.steps), flown.tracking, gusts)
    run.finish()
    flown.run = run
    return flown


def _replan(planner: Replanner, flown: _Flown, k: int, weights: TrackerWeights) -> None:
    """Re-plan from the state measured at step ``k``; track the new plan if there is one."""
    run = flown.run
    measured = run.cols.measured(run.z, k)[:, 0]
    t0 = float(run.grid.times[k])
    try:
        # Lean: the tracker needs the new manoeuvre only, not its re-flight or footprint.
        result = planner.replan_lean(
            flown.previous,
            enu_state(measured, float(run.z[4, 0]), flown.plan.heading_xy),
            max_wall_s=REPLAN_WALL_S,
        )
    except ScenarioError:  # e.g. the estimate is past the release point
        flown.failed += 1
        return
    if result.status != "optimal" or result.manoeuvre is None:
        flown.failed += 1
        return
    new = result.manoeuvre
    grid = reference_grid(run.grid, new, t0)
    flown.tracking = reference_tracking(new, grid, weights, t0, flown.tracking)
    run.grid, run.law = grid, release_law(new)
    flown.previous, flown.plan = result, new
    flown.replans += 1


def enu_state(measured: np.ndarray, pitch: float, heading_xy: Any) -> ReplanInputs:
    """The re-plan from the estimate (p_x, v_x, p_z, v_z, p_y, v_y) in the plane of
    ``heading_xy`` (x_T = heading, y_T to its left): its ENU state, no new wind, no risk."""
    e, n = (float(v) for v in heading_xy)
    px, vx, pz, vz, py, vy = (float(v) for v in measured)
    state = VehicleState(
        (px * e - py * n, px * n + py * e, pz),
        (vx * e - vy * n, vx * n + vy * e, vz),
        float(np.clip(pitch, -1.5708, 1.5708)),
    )
    return ReplanInputs(state)


def by_trigger(parts: list[Flights]) -> Flights:
    """One sample's (clock, impact, stuck) columns each -> all clock, all impact, all stuck."""
    order = np.arange(3 * len(parts)).reshape(len(parts), 3).T.ravel()
    return Flights.concatenate(parts).take(order)


def assess_replanning(planner: Replanner, result: PlanResult, budget: Budget) -> None:
    """Add ``closed_loop_replanning`` to the plan's risk when its scenario asks for it
    (``risk.replan_hz`` > 0) and it fits in ``budget``; else say in ``omitted`` why not."""
    plan = result.manoeuvre
    settings = plan.scenario.risk if plan is not None else None
    if plan is None or settings is None or settings.replan_hz <= 0.0:
        return
    if result.risk is None:
        reason = "not flown: it is part of the risk figures, and there are none (risk.samples)"
        result.omitted.append({"part": "risk.closed_loop_replanning", "reason": reason})
        return
    window = max(plan.release_time - ARM_S, 0.0)
    replans = settings.replan_samples * int(window * settings.replan_hz)
    needed = replans * REPLAN_COST_S + settings.replan_samples * SAMPLE_COST_S
    if not budget.fits(needed):
        reason = (
            f"not flown: about {replans} re-plans take about {needed:.0f} s here and "
            f"{budget.left_s():.1f} s of the deadline was left; give a longer deadline_s or "
            "a lower risk.replan_hz or risk.replan_samples"
        )
        result.omitted.append({"part": "risk.closed_loop_replanning", "reason": reason})
        return
    uncertainty = Uncertainty.from_dict(plan.scenario.uncertainty)
    run = replanning_monte_carlo(
        planner, result, uncertainty, settings.replan_samples, settings.seed, settings.replan_hz
    )
    result.risk["closed_loop_replanning"] = replanning_figures(
        run, plan.scenario.constraints.min_clearance_m, release_law(plan).gradual
    )


def replanning_figures(run: ReplanningRun, min_clearance_m: float, gradual: bool) -> dict:
    """The JSON-ready figures of a :class:`ReplanningRun` (``schemas.ReplanningFigures``)."""

    def figures(outcomes: Outcomes) -> dict[str, Any]:
        return outcome_figures(outcomes, min_clearance_m, gradual)

    return {
        "replan_hz": run.rate_hz,
        "samples": run.samples,
        "replans": run.replans,
        "failed_replans": run.failed_replans,
        "wall_ms": run.wall_s * 1e3,
        "predicted_impact": figures(run.replanning),
        "time_trigger": figures(run.replanning_time_trigger),
        "tracker_only": figures(run.tracker_only),
    }
