"""The gripper, the payload aboard and its fall to the ground.

MAV_CMD_DO_GRIPPER (211) with param2 = GRIPPER_ACTION_RELEASE (0) opens the
gripper; the payload leaves ``gripper_latency_s`` later (the release
mechanism's own delay, the ``gripper_latency_s`` of the plan's uncertainty
model) unless the gripper is stuck. Its fall is the paper's ideal ballistic
point (no drag) from the vehicle's state at that moment down to the ground, a
level plane ``ground_down_m`` below the EKF origin (NED down).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.model.constants import GRAVITY_MPS2

GRIPPER_ACTION_RELEASE = 0
GRIPPER_ACTION_GRAB = 1


@dataclass
class Payload:
    """The payload: aboard or not, when the gripper opened, where it left and landed."""

    mass_kg: float
    latency_s: float
    stuck: bool = False
    opened_at: float | None = None
    left_at: float | None = None
    release_state: list[float] | None = None
    landing_ned: list[float] | None = None
    landing_time: float | None = None

    @property
    def aboard_kg(self) -> float:
        return 0.0 if self.left_at is not None else self.mass_kg

    def open(self, now: float) -> None:
        if self.opened_at is None:
            self.opened_at = now

    def update(self, now: float, x: np.ndarray, ground_down_m: float) -> bool:
        """Let the payload go when its time has come; True at the moment it leaves."""
        if self.opened_at is None or self.left_at is not None or self.stuck:
            return False
        if now < self.opened_at + self.latency_s:
            return False
        self.left_at = now
        self.release_state = [float(v) for v in x[:6]]
        p, v = x[:3], x[3:6]
        height = ground_down_m - float(p[2])
        down = float(v[2])
        fall = (-down + math.sqrt(max(down * down + 2.0 * GRAVITY_MPS2 * height, 0.0))) / (
            GRAVITY_MPS2
        )
        self.landing_time = now + fall
        self.landing_ned = [float(p[0] + v[0] * fall), float(p[1] + v[1] * fall), ground_down_m]
        return True
