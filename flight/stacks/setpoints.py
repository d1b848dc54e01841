"""Local NED setpoints with feed-forward: position, velocity, acceleration, yaw and yaw rate.

PX4's TrajectorySetpoint asks for setpoints that are "kinematically
consistent" (msg/TrajectorySetpoint.msg): the acceleration is the
derivative of the velocity, the velocity the derivative of the position. The
plan's trajectory (ENU, at ``plan["dt_s"]``) has positions and velocities
from one integration; the acceleration is the time derivative of those same
velocities (``numpy.gradient`` on the plan's own grid) and is interpolated
onto the export grid like them. The heading is fixed for the whole manoeuvre
(the plane T), so yaw is constant and the yaw rate is zero.

NED about the target: (N, E, D) = (y, x, -z) (shared/DESIGN.md); the
vehicle's NED origin is its EKF origin, so offset by the target's position
there before flying.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from flight.events import event_name, with_events
from flight.samples import ExportError, plan_heading, px4_yaw_rad, resample


@dataclass(frozen=True)
class Setpoints:
    """Setpoints at a fixed dt plus the exact event rows, local NED about the target."""

    t_s: np.ndarray
    stage: list[str]
    event: list[str]
    position_ned_m: np.ndarray  # (n, 3)
    velocity_ned_mps: np.ndarray  # (n, 3)
    acceleration_ned_mps2: np.ndarray  # (n, 3)
    yaw_rad: float
    yaw_rate_radps: float
    thrust_n: np.ndarray

    def __len__(self) -> int:
        return len(self.t_s)


def enu_to_ned(v: np.ndarray) -> np.ndarray:
    """(x east, y north, z up) -> (north, east, down), row-wise."""
    v = np.atleast_2d(v)
    return np.column_stack([v[:, 1], v[:, 0], -v[:, 2]])


def acceleration_enu(plan: dict[str, Any], t: np.ndarray) -> np.ndarray:
    """d v / d t of the plan's trajectory, interpolated at ``t`` (ENU, m/s^2)."""
    source = plan["trajectory"]
    t_src = np.array([s["t_s"] for s in source], dtype=float)
    keep = np.append(np.diff(t_src) > 0, True)  # The later of equal times, as in resample.
    t_src = t_src[keep]
    v_src = np.array([s["velocity_mps"] for s in source], dtype=float)[keep]
    if len(t_src) < 2:
        return np.zeros((len(t), 3))
    a_src = np.gradient(v_src, t_src, axis=0)
    return np.column_stack([np.interp(t, t_src, a_src[:, i]) for i in range(3)])


def setpoints(plan: dict[str, Any], dt: float, max_samples: int = 200_000) -> Setpoints:
    """The plan as NED setpoints every ``dt`` s, with rows at the release and the end of flow."""
    samples = with_events(plan, resample(plan, dt, max_samples))
    if len(samples) < 2:
        raise ExportError("trajectory", "the trajectory has fewer than two samples", len(samples))
    acc = acceleration_enu(plan, samples.t_s)
    return Setpoints(
        t_s=samples.t_s,
        stage=list(samples.stage),
        event=[event_name(samples, i) for i in range(len(samples))],
        position_ned_m=enu_to_ned(samples.position_m),
        velocity_ned_mps=enu_to_ned(samples.velocity_mps),
        acceleration_ned_mps2=enu_to_ned(acc),
        yaw_rad=px4_yaw_rad(plan_heading(plan)),
        yaw_rate_radps=0.0,
        thrust_n=samples.thrust_n,
    )
