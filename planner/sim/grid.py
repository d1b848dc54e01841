"""The time grid the Monte Carlo flies: each shooting interval split into equal steps.

The plan holds its control over each interval (the multiple shooting of
eq. 16); the simulation takes ``steps_per_interval`` RK4 steps per interval,
so with one step and no uncertainty it repeats the plan's own F exactly. The
closed loop updates its control once per step.

After the plan, a stuck payload's flight goes on in steps of
:data:`RECOVERY_STEP_S` (the tracker's best effort: level attitude, full
thrust) until it climbs or hits the terrain, as in :mod:`planner.report.verify`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.model.environment import InPlane, terrain_gradient
from planner.report.manoeuvre import Manoeuvre

RECOVERY_STEP_S = 0.1
RECOVERY_LIMIT_S = 3.0
"""How long after t_f a stuck vehicle is followed, in steps of RECOVERY_STEP_S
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
    thrust_in_plane : planned in-plane thrust f_th c_th per step (N), eq. 7.
    crosswind_force : the roll's planned force across (N): it holds the planned
        crosswind drag, k w_perp |w_perp| (eq. 7), against it.
    usable_thrust : f_th bar (N), the limit of the total thrust.
    plane : wind and terrain along the plan's plane T.
    side_slope : y_T . r, the terrain's rise per metre across the track.
    release_time : the planned t_rel (s).
    """

    times: np.ndarray
    dt: np.ndarray
    interval: np.ndarray
    theta_ref: np.ndarray
    thrust_in_plane: np.ndarray
    crosswind_force: float
    usable_thrust: float
    plane: InPlane
    side_slope: float
    release_time: float

    @property
    def steps(self) -> int:
        return len(self.dt)

    @property
    def final_time(self) -> float:
        return float(self.times[-1])


def step_grid(plan: Manoeuvre, steps_per_interval: int) -> StepGrid:
    """The grid of ``plan`` with ``steps_per_interval`` equal steps per interval."""
    if steps_per_interval < 1:
        raise ValueError(f"steps_per_interval must be at least 1, not {steps_per_interval}")
    n = steps_per_interval
    interval = np.repeat(np.arange(plan.shape.intervals), n)
    dt = np.repeat(np.diff(plan.node_times) / n, n)
    times = np.concatenate([[0.0], np.cumsum(dt)])
    # The last boundary is the plan's t_f exactly, not a sum of rounded steps.
    times[n::n] = plan.node_times[1:]
    vehicle = plan.scenario.vehicle
    k = vehicle.drag_k_kg_per_m
    across = float(plan.plane.wind_across)
    gradient = terrain_gradient(plan.scenario.environment.terrain)
    east, north = plan.heading_xy
    return StepGrid(
        times=times,
        dt=np.diff(times),
        interval=interval,
        theta_ref=plan.controls[interval, 0].copy(),
        thrust_in_plane=plan.controls[interval, 1] * plan.thrust_limit,
        crosswind_force=-k * across * abs(across),
        usable_thrust=vehicle.usable_thrust_n,
        plane=plan.plane,
        side_slope=-gradient[0] * north + gradient[1] * east,
        release_time=plan.release_time,
    )
