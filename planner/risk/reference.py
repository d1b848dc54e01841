"""A re-planned reference on the flight's own step grid: what the closed loop tracks next.

When the closed loop re-plans (:mod:`planner.replan.closed_loop`), the new plan
starts at the state measured at time t0 and has nodes of its own. The flight
keeps its step grid (its gusts and navigation noise are drawn on it), so
the new plan is laid on that grid from the step of t0: each step flies the
new plan's control of the interval its middle falls in (held after the new
plan's end), and the tracker is rebuilt about the new plan's nominal flight
over those steps (:func:`reference_tracking`). With t0 = 0 and the plan's own
grid this is the tracker of the plan itself.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from planner.model.ballistics import landing_along_plane
from planner.report.manoeuvre import Manoeuvre
from planner.risk.columns import STUCK, TIME
from planner.risk.compiled import engine_on
from planner.risk.draws import draw
from planner.risk.simulate import Tracking, fly
from planner.risk.uncertainty import Uncertainty
from planner.sim.grid import StepGrid, planning_model
from planner.sim.mass import ReleaseLaw, release_law
from planner.sim.plane import Air
from planner.sim.tracker import TrackerWeights, tracker_gains


def reference_grid(grid: StepGrid, plan: Manoeuvre, t0: float) -> StepGrid:
    """``grid`` with the controls of ``plan`` (which starts at ``t0``) from t0's step on,
    and its release time."""
    k0 = first_step(grid, t0)
    middle = grid.times[k0:-1] + 0.5 * grid.dt[k0:] - t0
    j = np.clip(
        np.searchsorted(plan.node_times, middle, side="right") - 1, 0, len(plan.controls) - 1
    )
    theta_ref, thrust = grid.theta_ref.copy(), grid.thrust_in_plane.copy()
    lateral = grid.lateral_force.copy()
    in_plane, _ = plan.interval_thrust()
    crosswind = plan.air_at(plan.states[:-1, 0], plan.states[:-1, 2]).wind_across
    holding = -np.sign(crosswind) * plan.crosswind_drag_n(plan.states[:-1])
    theta_ref[k0:] = plan.controls[j, 0]
    thrust[k0:] = in_plane[j]
    lateral[k0:] = holding[j]
    return replace(
        grid,
        theta_ref=theta_ref,
        thrust_in_plane=thrust,
        lateral_force=lateral,
        release_time=t0 + plan.release_time,
    )


def first_step(grid: StepGrid, t0: float) -> int:
    """The step that starts at or just after ``t0`` (a re-plan takes over from there)."""
    return min(int(np.searchsorted(grid.times, t0 - 1e-9)), grid.steps)


def reference_tracking(
    plan: Manoeuvre,
    grid: StepGrid,
    weights: TrackerWeights,
    t0: float = 0.0,
    before: Tracking | None = None,
    stuck: bool = False,
) -> Tracking:
    """The tracker about ``plan`` flown on ``grid`` (a :func:`reference_grid`) from ``t0``:
    its nominal flight in the planning model without uncertainty from the plan's first
    state, and the LQR gains along it; the steps before t0 keep those of ``before``.
    ``stuck``: the payload never leaves (the reference of a stuck payload's flight)."""
    k0 = first_step(grid, t0)
    vehicle, payload = plan.scenario.vehicle, plan.scenario.payload
    # The tracker tracks the plan: its nominal flight is the planning model's, not the
    # truth model's (whose drift from the plan is what the tracker is there to correct).
    sub = replace(_steps_from(grid, k0), flown=planning_model(vehicle))
    law = release_law(plan)
    release_time = np.inf if stuck else sub.release_time
    if t0 == 0.0:
        nominal = _nominal_flight(plan, sub, law, STUCK if stuck else TIME)
    else:
        nominal = interpolated(plan, sub.times - t0)
    mass = nominal_mass(law, sub, release_time, payload.mass_kg, vehicle.mass_kg)
    u = np.vstack([sub.theta_ref, sub.thrust_in_plane])
    p = sub.plane
    n = sub.steps
    # With a profile the tracker linearises about the wind at the nominal's heights.
    w = plan.air_at(nominal[:-1, 0], nominal[:-1, 2]) if plan.profiled else p
    air = Air(*(np.broadcast_to(c, (n,)) for c in (w.wind_along, w.wind_across, w.wind_vertical)))
    gains = tracker_gains(
        nominal[:-1].T,
        u,
        sub.dt,
        mass,
        vehicle.drag_k_kg_per_m,
        vehicle.pitch_gain_per_s,
        air,
        weights,
        plan.drag_vector,
        compiled=engine_on(),
    )
    px, vx, pz, vz, _ = plan.states[plan.release_node]
    aim = float(landing_along_plane(float(px), float(vx), float(pz), float(vz), float(p.rise)))
    limit = grid.usable_thrust if weights.thrust_limit_n is None else weights.thrust_limit_n
    if k0 == 0 or before is None:
        return Tracking(nominal, u, mass, gains, aim, limit)
    return Tracking(
        np.concatenate([before.nominal[:k0], nominal]),
        np.concatenate([before.nominal_u[:, :k0], u], axis=1),
        np.concatenate([before.nominal_mass[:k0], mass]),
        replace(gains, in_plane=np.concatenate([before.gains.in_plane[:k0], gains.in_plane])),
        aim,
        limit,
    )


def nominal_mass(
    law: ReleaseLaw, grid: StepGrid, release_time: float, payload_kg: float, vehicle_kg: float
) -> np.ndarray:
    """(M,) the nominal mass of each step of ``grid``: 1 / the step's mean 1/m, all steps in
    one call of the release law (elementwise: each step's number is its own call's)."""
    steps = np.ones(grid.steps)
    inverse = law.inverse_mass(
        grid.times[:-1], grid.dt, release_time * steps, payload_kg * steps, vehicle_kg
    )
    return 1.0 / inverse


def _nominal_flight(plan: Manoeuvre, grid: StepGrid, law: ReleaseLaw, trigger: int) -> np.ndarray:
    """(M+1, 5): the plan's controls flown on ``grid`` without uncertainty (the plan's own
    grid: its sub-steps of the shooting intervals, exactly as the Monte Carlo flies),
    released on the clock or (``trigger`` STUCK) never."""
    nominal_draws = draw(plan, grid, Uncertainty.none(), 1, np.random.default_rng(0))
    flown = fly(
        grid, law, plan.states[0], nominal_draws, np.zeros(1, int), np.full(1, trigger), record=True
    )
    assert flown.path is not None
    return flown.path[:, :5, 0]


def interpolated(plan: Manoeuvre, times: np.ndarray) -> np.ndarray:
    """(len(times), 5): the plan's states at ``times`` (its own clock), from its nodes:
    positions by cubic Hermite on the node velocities, the rest linear; held past t_f.

    A re-planned reference's steps do not fall on its nodes; a re-flight of each
    re-plan on the flight's grid would cost a hundred tiny numpy steps for centimetres.
    """
    t = np.clip(times, 0.0, plan.node_times[-1])
    nodes, x = plan.node_times, plan.states
    j = np.clip(np.searchsorted(nodes, t, side="right") - 1, 0, len(nodes) - 2)
    h = nodes[j + 1] - nodes[j]
    s = np.where(h > 0.0, (t - nodes[j]) / np.where(h > 0.0, h, 1.0), 0.0)
    out = np.empty((len(t), 5))
    for row in range(5):
        out[:, row] = x[j, row] + s * (x[j + 1, row] - x[j, row])
    for position, velocity in ((0, 1), (2, 3)):
        h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
        h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
        out[:, position] = (
            h00 * x[j, position]
            + h10 * h * x[j, velocity]
            + h01 * x[j + 1, position]
            + h11 * h * x[j + 1, velocity]
        )
    return out


def _steps_from(grid: StepGrid, k0: int) -> StepGrid:
    """The steps of ``grid`` from ``k0`` on (absolute times kept)."""
    return replace(
        grid,
        times=grid.times[k0:],
        dt=grid.dt[k0:],
        interval=grid.interval[k0:],
        theta_ref=grid.theta_ref[k0:],
        thrust_in_plane=grid.thrust_in_plane[k0:],
    )
