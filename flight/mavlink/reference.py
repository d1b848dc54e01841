"""A plan as the executor flies it: position, velocity and acceleration at any time, and setpoints.

The plan's trajectory (ENU about the target, ``dt_s`` apart) is interpolated
linearly; the acceleration is the time derivative of the plan's own velocities
(:func:`flight.stacks.setpoints.acceleration_enu`, kinematically consistent as
PX4's TrajectorySetpoint asks). ``key`` picks the nominal ``trajectory`` or the
stuck-payload branch ``failsafe_trajectory``. Times are the plan's (0 at its
first state); outside the plan the first or last state holds.

:class:`Setpoint` is one SET_POSITION_TARGET_LOCAL_NED in the vehicle's frame
(MAV_FRAME_LOCAL_NED) with its type_mask: the fields it leaves out have their
POSITION_TARGET_TYPEMASK bits set (common.xml).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from flight.mavlink.frames import LocalFrame, enu_to_ned

IGNORE_POSITION = 1 | 2 | 4
IGNORE_VELOCITY = 8 | 16 | 32
IGNORE_ACCELERATION = 64 | 128 | 256
IGNORE_YAW_RATE = 2048
PVA = IGNORE_YAW_RATE
"""Position, velocity and acceleration feed-forward and yaw: everything but the yaw rate."""
VELOCITY_ONLY = IGNORE_POSITION | IGNORE_ACCELERATION | IGNORE_YAW_RATE
ACCELERATION_ONLY = IGNORE_POSITION | IGNORE_VELOCITY | IGNORE_YAW_RATE


@dataclass(frozen=True)
class Setpoint:
    """A local NED setpoint (m, m/s, m/s^2, rad) and its type_mask."""

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    yaw_rad: float
    type_mask: int = PVA

    def fields(self) -> list[float]:
        """x, y, z, vx, vy, vz, afx, afy, afz, yaw, yaw_rate in the message's order."""
        values = [*self.position, *self.velocity, *self.acceleration, self.yaw_rad, 0.0]
        return [float(v) for v in values]


class PlanReference:
    """One trajectory of a plan (``trajectory`` or ``failsafe_trajectory``) in time."""

    def __init__(self, plan: dict[str, Any], key: str = "trajectory", lead_s: float = 0.0) -> None:
        from flight.stacks.setpoints import acceleration_enu

        samples = plan.get(key) or []
        if len(samples) < 2:
            raise ValueError(f"the plan's {key} has fewer than two samples")
        t = np.array([s["t_s"] for s in samples], dtype=float)
        keep = np.append(np.diff(t) > 0, True)  # The later of equal times, as the exports.
        self.t = t[keep]
        self.position = np.array([s["position_m"] for s in samples], dtype=float)[keep]
        self.velocity = np.array([s["velocity_mps"] for s in samples], dtype=float)[keep]
        self.mass = np.array([s["mass_kg"] for s in samples], dtype=float)[keep]
        self.pitch = np.array([s["pitch_rad"] for s in samples], dtype=float)[keep]
        self.acceleration = acceleration_enu({"trajectory": samples}, self.t)
        self.yaw_rad = math.radians(float(plan["heading_deg"]))
        self.release_time = float((plan.get("release") or {}).get("time_s", math.inf))
        self.key = key
        self.lead_s = lead_s

    @property
    def end_time(self) -> float:
        return float(self.t[-1])

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """ENU position and velocity at plan time ``t``, and the acceleration
        :attr:`lead_s` later (the feed-forward, asked ahead of the tilt's lag)."""
        return (
            self._interp(self.position, t),
            self._interp(self.velocity, t),
            self._interp(self.acceleration, min(t + self.lead_s, self.end_time)),
        )

    def mass_kg(self, t: float) -> float:
        return float(np.interp(t, self.t, self.mass))

    def pitch_rad(self, t: float) -> float:
        """theta of eq. 6 as planned at ``t``."""
        return float(np.interp(t, self.t, self.pitch))

    def setpoint(self, t: float, frame: LocalFrame) -> Setpoint:
        """The plan at ``t`` as a setpoint in the vehicle's frame."""
        p, v, a = self.state(t)
        return Setpoint(frame.to_local(p), enu_to_ned(v), enu_to_ned(a), self.yaw_rad)

    def _interp(self, values: np.ndarray, t: float) -> np.ndarray:
        return np.array([np.interp(t, self.t, values[:, i]) for i in range(3)])


def hold_setpoint(position_ned: np.ndarray, yaw_rad: float) -> Setpoint:
    """Hold still at ``position_ned``."""
    zero = np.zeros(3)
    return Setpoint(np.asarray(position_ned, float), zero, zero, yaw_rad)


def brake_and_climb(climb_mps: float, yaw_rad: float) -> Setpoint:
    """Stop over the ground and climb at ``climb_mps``: a velocity setpoint."""
    zero = np.zeros(3)
    return Setpoint(zero, np.array([0.0, 0.0, -climb_mps]), zero, yaw_rad, VELOCITY_ONLY)


def level_full_climb(yaw_rad: float) -> Setpoint:
    """Level with all the thrust there is: straight up at more than the vehicle can give
    (an acceleration setpoint the controller clips to its thrust ceiling at zero tilt)."""
    zero = np.zeros(3)
    return Setpoint(zero, zero, np.array([0.0, 0.0, -30.0]), yaw_rad, ACCELERATION_ONLY)
