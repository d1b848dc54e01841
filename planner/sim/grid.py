"""The time grid the Monte Carlo flies: each shooting interval split into equal steps.

The plan holds its control over each interval (the multiple shooting of
eq. 16); the simulation takes ``steps_per_interval`` RK4 steps per interval,
so with one step and no uncertainty it repeats the plan's own F exactly. The
closed loop updates its control once per step.

After the plan, every flight goes on in steps of :data:`RECOVERY_STEP_S` (the
tracker's best effort: level attitude, full thrust) until it is safe or hits the
terrain (:mod:`planner.risk.recovery`), as in :mod:`planner.report.verify`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from planner.airspace.obstacles import NoFly
from planner.model.airframe import FlownVehicle, TruthModel
from planner.model.environment import InPlane, terrain_gradient
from planner.model.vehicle import Vehicle
from planner.report.manoeuvre import Manoeuvre
from planner.report.verify import levelling_thrust_n
from planner.sim.profile_air import ProfileAir, profile_air_of

RECOVERY_STEP_S = 0.1
RECOVERY_LIMIT_S = 3.0
"""How long after t_f a flight is followed, in steps of RECOVERY_STEP_S
(K_theta dt = 0.4, well inside RK4's stable and accurate range)."""


@dataclass(frozen=True)
class StepGrid:
    """Steps of one plan: times (M+1,), dt (M,), the plan's control per step.

    Attributes
    ----------
    times : step boundaries from the start (s), the last one t_f.
    dt : step lengths (s).
    interval : the shooting interval of each step.
    theta_ref : planned pitch reference per step (rad), eq. 6.
    thrust_in_plane : planned in-plane thrust f_th c_th per step (N), eq. 7, at the start
        node of the step's interval.
    lateral_force : the roll's planned force across per step (N): it holds the planned
        crosswind drag against it, -k w_perp |w_perp| with eq. 13 (constant), eq. 2's
        -k |v - w| w_perp at the interval's start node.
    usable_thrust : f_th bar (N), the limit of the total thrust.
    min_thrust : the flight stack's floor of the total thrust (N).
    levelling_thrust : the total thrust a flight levels off with after t_f (N; the
        re-flight's rule, :func:`planner.report.verify.levelling_thrust_n`).
    flown : the truth model the flights fly (:class:`FlownVehicle`).
    plane : wind and terrain along the plan's plane T.
    side_slope : y_T . r, the terrain's rise per metre across the track.
    ground : a DEM's raster along the heading, or None (the plane).
    release_time : the planned t_rel (s).
    """

    times: np.ndarray
    dt: np.ndarray
    interval: np.ndarray
    theta_ref: np.ndarray
    thrust_in_plane: np.ndarray
    lateral_force: np.ndarray
    usable_thrust: float
    min_thrust: float
    levelling_thrust: float
    plane: InPlane
    side_slope: float
    release_time: float
    flown: FlownVehicle
    ground: Any = None
    """Over a DEM the raster along the heading (``planner.terrain.site.DemLine``): the
    flights' clearance and landings are on it (across the track as on the track); None:
    the plane of ``plane.rise`` and ``side_slope``."""
    wind: ProfileAir | None = None
    """The plan's wind profile as the flights meet it (:mod:`planner.sim.profile_air`);
    None: the uniform wind of ``plane``."""
    obstacles: tuple = ()
    """The request's tree lines, buildings and power lines (``planner.airspace`` prisms
    and wires, ENU): a flight's clearance is to them too. No-fly zones are not in it."""
    heading_xy: tuple[float, float] = (0.0, 1.0)
    """x_T in ENU (east, north): a flight's (p_x, p_y) in ENU, for ``obstacles``."""

    @property
    def steps(self) -> int:
        return len(self.dt)

    @property
    def final_time(self) -> float:
        return float(self.times[-1])

    @property
    def crosswind_force(self) -> float:
        """The roll's planned force across at the start (N)."""
        return float(self.lateral_force[0])


def step_grid(
    plan: Manoeuvre, steps_per_interval: int, model: TruthModel | None = None
) -> StepGrid:
    """The grid of ``plan`` with ``steps_per_interval`` equal steps per interval, flown in
    the truth model ``model`` (default: the scenario's)."""
    if steps_per_interval < 1:
        raise ValueError(f"steps_per_interval must be at least 1, not {steps_per_interval}")
    n = steps_per_interval
    interval = np.repeat(np.arange(plan.shape.intervals), n)
    dt = np.repeat(np.diff(plan.node_times) / n, n)
    times = np.concatenate([[0.0], np.cumsum(dt)])
    # The last boundary is the plan's t_f exactly, not a sum of rounded steps.
    times[n::n] = plan.node_times[1:]
    vehicle = plan.scenario.vehicle
    gradient = terrain_gradient(plan.scenario.environment.terrain)
    east, north = plan.heading_xy
    in_plane, _ = plan.interval_thrust()
    # The roll holds the drag of the crosswind, opposite to w_perp.
    holding = -np.sign(_crosswind(plan)) * plan.crosswind_drag_n(plan.states[:-1])
    side_slope = -gradient[0] * north + gradient[1] * east
    return StepGrid(
        times=times,
        dt=np.diff(times),
        interval=interval,
        theta_ref=plan.controls[interval, 0].copy(),
        thrust_in_plane=in_plane[interval],
        lateral_force=holding[interval],
        usable_thrust=vehicle.usable_thrust_n,
        min_thrust=vehicle.min_thrust_n,
        levelling_thrust=levelling_thrust_n(plan.scenario),
        plane=plan.plane,
        side_slope=side_slope,
        release_time=plan.release_time,
        flown=FlownVehicle.of(model or plan.scenario.truth_model, vehicle),
        ground=None if plan.scenario.site is None else plan.ground,
        wind=profile_air_of(plan, side_slope),
        obstacles=_solid_obstacles(plan),
        heading_xy=(float(east), float(north)),
    )


def _solid_obstacles(plan: Manoeuvre) -> tuple:
    """The prisms and wires a sampled flight can strike (a no-fly zone is a rule, not a
    thing: the plan keeps out of it, a flight's drift into it is no contact)."""
    airspace = plan.scenario.airspace
    if airspace is None:
        return ()
    return tuple(o for o in airspace.order if not isinstance(o, NoFly))


def _crosswind(plan: Manoeuvre) -> Any:
    """w_perp at each interval's start node (one number for the uniform wind)."""
    return plan.air_at(plan.states[:-1, 0], plan.states[:-1, 2]).wind_across


def planning_model(vehicle: Vehicle) -> FlownVehicle:
    """The truth model with every part off: the plan's own eq. 13 (or eq. 2) and eq. 6."""
    return FlownVehicle.of(TruthModel.planning(vehicle), vehicle)


def stuck_grid(
    plan: Manoeuvre, steps_per_interval: int, detection_s: float, model: TruthModel | None = None
) -> StepGrid:
    """The grid a stuck payload flies: ``plan``'s steps until the failure is known, at
    t_rel + ``detection_s``, then its stuck-payload branch's steps (the branch's controls
    at their planned times: the vehicle is ``detection_s`` late on it). Without a branch,
    or detected after the branch's end, the plan's own grid."""
    nominal = step_grid(plan, steps_per_interval, model)
    if plan.failsafe is None:
        return nominal
    branch = step_grid(plan.failsafe, steps_per_interval, model)
    detected = plan.release_time + detection_s
    if detected >= min(branch.final_time, nominal.final_time) - 1e-9:
        return nominal
    # The nominal steps that start before detection (the last cut there), the branch's
    # from the one detection falls in (its first cut there).
    before = np.flatnonzero(nominal.times[:-1] < detected - 1e-9)
    after = np.flatnonzero(branch.times[1:] > detected + 1e-9)
    times = np.concatenate([nominal.times[before], [detected], branch.times[after + 1]])
    interval = np.concatenate(
        [nominal.interval[before], branch.interval[after] + plan.shape.intervals]
    )

    def joined(field: str) -> np.ndarray:
        return np.concatenate([getattr(nominal, field)[before], getattr(branch, field)[after]])

    return replace(
        nominal,
        times=times,
        dt=np.diff(times),
        interval=interval,
        theta_ref=joined("theta_ref"),
        thrust_in_plane=joined("thrust_in_plane"),
        lateral_force=joined("lateral_force"),
    )
