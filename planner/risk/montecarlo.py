"""The sampled flights of one plan: open loop and closed loop, both triggers, the stuck payload.

One call draws the samples (:mod:`planner.risk.draws`), flies them open loop
(the planned controls, the clock trigger; :data:`OPEN_LOOP_STEPS` RK4 steps
per shooting interval, the plan's own F) and closed loop (the tracker of
:mod:`planner.sim.tracker` at :data:`CLOSED_LOOP_STEPS` steps per interval,
about 30 Hz on the paper's drop, with the clock and the predicted-impact
trigger), each with its stuck-payload columns, and lands the payloads
(:mod:`planner.sim.payload_flight`). Open and closed loop fly the same
samples: the same vehicles, winds and gusts.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

import schemas
from planner.report.manoeuvre import Manoeuvre
from planner.risk.columns import IMPACT, STUCK, TIME
from planner.risk.draws import Draws, draw
from planner.risk.reference import reference_tracking
from planner.risk.simulate import Flights, Tracking, fly
from planner.risk.uncertainty import Uncertainty
from planner.sim.grid import StepGrid, step_grid, stuck_grid
from planner.sim.mass import release_law
from planner.sim.payload_flight import drag_landing, ideal_landing
from planner.sim.profile_air import perturbed_profile_air
from planner.sim.tracker import TrackerWeights

OPEN_LOOP_STEPS = 1
CLOSED_LOOP_STEPS = 2


@dataclass(frozen=True)
class Outcomes:
    """Per-sample results of one loop and trigger (arrays (S,), metres).

    along, across : the aimed parcel's landing from the target, along x_T and y_T.
    centroid_along, centroid_across : the mass-weighted landing (gradual release;
        nan for the immediate one).
    min_clearance : eq. 18 over the flight; stuck_crash : the same sample with the
        payload stuck hit the terrain.
    clearance_times : (K,) s, the plan's node times; clearance : (K, S) eq. 18 of each
        flight there (the per-time band of :func:`planner.risk.figures.clearance_band`).
    """

    trigger: schemas.ReleaseTrigger
    along: np.ndarray
    across: np.ndarray
    centroid_along: np.ndarray
    centroid_across: np.ndarray
    min_clearance: np.ndarray
    stuck_crash: np.ndarray
    clearance_times: np.ndarray
    clearance: np.ndarray


@dataclass(frozen=True)
class MonteCarlo:
    """The three flights of :func:`monte_carlo` and what they were flown with."""

    uncertainty: Uncertainty
    samples: int
    seed: int
    min_clearance_m: float
    gradual: bool
    open_loop: Outcomes
    closed_loop: Outcomes
    closed_loop_time_trigger: Outcomes


def monte_carlo(
    plan: Manoeuvre,
    uncertainty: Uncertainty,
    samples: int = 500,
    seed: int = 1,
    weights: TrackerWeights | None = None,
    closed_loop: bool = True,
    tracking: Tracking | None = None,
) -> MonteCarlo:
    """Fly ``samples`` draws of ``uncertainty`` about ``plan`` (numpy Generator ``seed``);
    ``closed_loop`` False flies the open loop only (and reports it for all three).
    ``tracking``: :func:`nominal_tracking` of ``plan`` and ``weights``, when the caller has
    it already (it depends on neither the uncertainty nor the samples)."""
    rng = np.random.default_rng(seed)
    draws = draw_samples(plan, uncertainty, samples, rng, navigation=closed_loop)
    open_loop = open_loop_outcomes(plan, draws, uncertainty)
    time_trigger = impact = open_loop
    if closed_loop:
        tracking = tracking or nominal_tracking(plan, weights or TrackerWeights())
        impact, time_trigger = closed_loop_outcomes(plan, draws, uncertainty, tracking, weights)
    return MonteCarlo(
        uncertainty=uncertainty,
        samples=samples,
        seed=seed,
        min_clearance_m=plan.scenario.constraints.min_clearance_m,
        gradual=release_law(plan).gradual,
        open_loop=open_loop,
        closed_loop=impact,
        closed_loop_time_trigger=time_trigger,
    )


def draw_samples(
    plan: Manoeuvre,
    uncertainty: Uncertainty,
    samples: int,
    rng: np.random.Generator,
    navigation: bool = True,
) -> Draws:
    """The draws both loops fly (the closed loop's grid sets the estimate's noise and the
    gusts' span: a failsafe plan's stuck flights may fly the longer grid of its branch)."""
    grid = step_grid(plan, CLOSED_LOOP_STEPS)
    if plan.failsafe is not None:
        actuator = plan.scenario.payload.release.actuator
        delay = uncertainty.stuck_detection_delay_s(actuator)
        stuck = stuck_grid(plan, CLOSED_LOOP_STEPS, delay)
        grid = max(grid, stuck, key=lambda g: (g.steps, g.final_time))
    return draw(plan, grid, uncertainty, samples, rng, navigation=navigation)


def open_loop_outcomes(plan: Manoeuvre, draws: Draws, uncertainty: Uncertainty) -> Outcomes:
    """The planned controls flown by every sample, released on the clock; the stuck
    payload's flights fly a failsafe plan's branch (:func:`branch_stuck_crash`)."""
    samples = draws.samples
    s = np.arange(samples)
    grid = step_grid(plan, OPEN_LOOP_STEPS)
    branch = plan.failsafe is not None
    columns, triggers = (
        (s, np.full(samples, TIME)) if branch else (np.r_[s, s], _triggers(samples, TIME))
    )
    flights = fly(grid, release_law(plan), plan.states[0], draws, columns, triggers)
    stuck = (
        branch_stuck_crash(plan, draws, uncertainty, OPEN_LOOP_STEPS)
        if branch
        else flights.stuck_crash[-samples:]
    )
    landing = landing_of(plan, draws, uncertainty)
    return landing.outcomes("time", flights, grid, slice(0, samples), stuck)


def closed_loop_outcomes(
    plan: Manoeuvre,
    draws: Draws,
    uncertainty: Uncertainty,
    tracking: Tracking,
    weights: TrackerWeights | None = None,
) -> tuple[Outcomes, Outcomes]:
    """The tracker flown by every sample: (predicted-impact trigger, clock trigger); a
    failsafe plan's stuck flights track its branch (``weights``: that tracker's)."""
    samples = draws.samples
    s = np.arange(samples)
    grid = step_grid(plan, CLOSED_LOOP_STEPS)
    branch = plan.failsafe is not None
    released = np.r_[np.full(samples, TIME), np.full(samples, IMPACT)]
    triggers = released if branch else np.r_[released, np.full(samples, STUCK)]
    columns = np.r_[s, s] if branch else np.r_[s, s, s]
    flights = fly(grid, release_law(plan), plan.states[0], draws, columns, triggers, tracking)
    stuck = (
        branch_stuck_crash(plan, draws, uncertainty, CLOSED_LOOP_STEPS, weights or TrackerWeights())
        if branch
        else flights.stuck_crash[-samples:]
    )
    landing = landing_of(plan, draws, uncertainty)
    impact = landing.outcomes("predicted_impact", flights, grid, slice(samples, 2 * samples), stuck)
    return impact, landing.outcomes("time", flights, grid, slice(0, samples), stuck)


def branch_stuck_crash(
    plan: Manoeuvre,
    draws: Draws,
    uncertainty: Uncertainty,
    steps_per_interval: int,
    weights: TrackerWeights | None = None,
) -> np.ndarray:
    """(S,) whether each sample, its payload stuck, touches the terrain: flying the plan
    until the failure is known (:meth:`Uncertainty.stuck_detection_delay_s` after t_rel),
    then the stuck-payload branch (:func:`planner.sim.grid.stuck_grid`), open loop or
    (``weights``) tracked, then levelling off (:mod:`planner.risk.recovery`)."""
    samples = draws.samples
    actuator = plan.scenario.payload.release.actuator
    grid = stuck_grid(plan, steps_per_interval, uncertainty.stuck_detection_delay_s(actuator))
    tracking = None if weights is None else reference_tracking(plan, grid, weights, stuck=True)
    flights = fly(
        grid,
        release_law(plan),
        plan.states[0],
        draws,
        np.arange(samples),
        np.full(samples, STUCK),
        tracking,
    )
    return flights.stuck_crash


def landing_of(plan: Manoeuvre, draws: Draws, uncertainty: Uncertainty) -> _Landing:
    """What lands the payloads of ``draws`` (ideal or with the model's drag, the aimed parcel)."""
    return _Landing(draws, uncertainty, plan.scenario.payload.release.aim == "centroid")


def _triggers(samples: int, released: int) -> np.ndarray:
    """``released`` for the first ``samples`` columns, then as many stuck ones."""
    return np.r_[np.full(samples, released), np.full(samples, STUCK)]


def nominal_tracking(plan: Manoeuvre, weights: TrackerWeights) -> Tracking:
    """The nominal flight on the closed loop's grid (no uncertainty) and the tracker about it."""
    return reference_tracking(plan, step_grid(plan, CLOSED_LOOP_STEPS), weights)


@dataclass(frozen=True)
class _Landing:
    """Lands the released payloads of a flight (ideal, or with the model's drag)."""

    draws: Draws
    uncertainty: Uncertainty
    aims_centroid: bool

    def _fall_wind(self, grid: StepGrid) -> Any:
        """The payload's true mean wind in its fall (3, n): the planned uniform wind and its
        error, or with a profile the columns' perturbed profile at the parcel's height (a
        function of the fall's state p_x, p_y, p_z, ...); per sample, as each trigger's
        block of columns is."""
        if grid.wind is None:
            p = grid.plane
            planned = np.array([[p.wind_along], [p.wind_across], [p.wind_vertical]])
            return self.draws.wind_error + planned
        scale, rotation = self.draws.wind_scale, self.draws.wind_rotation
        profile = grid.wind

        def wind(s: np.ndarray) -> np.ndarray:
            return np.array(perturbed_profile_air(profile, s[0], s[1], s[2], scale, rotation))

        return wind

    def outcomes(
        self,
        trigger: schemas.ReleaseTrigger,
        flights: Flights,
        grid: StepGrid,
        cols: slice,
        stuck: np.ndarray,
    ) -> Outcomes:
        """The outcomes of columns ``cols``, with ``stuck`` (S,) the same samples' stuck
        payload's crashes."""
        part = flights.take(cols).release
        rise, side = float(grid.plane.rise), grid.side_slope
        ideal = ideal_landing(part, rise, side, grid.ground)
        along, across = ideal.along, ideal.across
        u = self.uncertainty
        beta = u.payload_ballistic_coefficient_kg_per_m2
        if beta is not None:
            wind = self._fall_wind(grid)
            air_density = u.air_density_kg_per_m3
            dragged = drag_landing(part, wind, beta, air_density, rise, side, grid.ground)
            along, across = dragged.along, dragged.across
        # The centroid's parcels flew ideal; the first parcel's drag offset moves them alike.
        centroid_along = flights.centroid_along[cols] + (along - ideal.along)
        centroid_across = flights.centroid_across[cols] + (across - ideal.across)
        # The band at the plan's nodes (the boundaries where the shooting interval changes),
        # then along the pull-out's tail after t_f.
        nodes = np.r_[0, np.flatnonzero(np.diff(grid.interval)) + 1, grid.steps]
        tail = np.arange(grid.steps + 1, len(flights.clearance))
        tail_times = flights.tail_times if flights.tail_times is not None else np.zeros(0)
        return Outcomes(
            trigger=trigger,
            along=centroid_along if self.aims_centroid else along,
            across=centroid_across if self.aims_centroid else across,
            centroid_along=centroid_along,
            centroid_across=centroid_across,
            min_clearance=flights.min_clearance[cols],
            stuck_crash=stuck,
            clearance_times=np.r_[grid.times[nodes], tail_times],
            clearance=flights.clearance[np.r_[nodes, tail]][:, cols],
        )
