"""What the executor knows of the vehicle, from the messages it sends, and when it learnt it.

HEARTBEAT (mode, armed, autopilot), EXTENDED_SYS_STATE (landed or in the air),
GPS_GLOBAL_ORIGIN or HOME_POSITION (the EKF origin), LOCAL_POSITION_NED,
ATTITUDE, VFR_HUD (the collective thrust as its throttle, percent of full),
ESTIMATOR_STATUS (PX4) or EKF_STATUS_REPORT (ArduPilot), PARAM_VALUE and
COMMAND_ACK. Times are the executor's clock at receipt.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flight.mavlink.frames import Origin, origin_of_home
from flight.mavlink.modes import MAV_MODE_FLAG_SAFETY_ARMED

MAV_LANDED_STATE_IN_AIR = 2
ESTIMATOR_NEEDED = 1 | 2 | 4 | 8 | 16 | 32
"""Attitude, horizontal and vertical velocity, relative and absolute horizontal position,
absolute vertical position: the same bits in PX4's ESTIMATOR_STATUS_FLAGS and ArduPilot's
EKF_STATUS_FLAGS (MAVLink common.xml, ardupilotmega.xml)."""
ESTIMATOR_BAD = 1024 | 2048
"""ESTIMATOR_GPS_GLITCH, ESTIMATOR_ACCEL_ERROR."""
EKF_BAD = 128 | 1024 | 32768
"""EKF_CONST_POS_MODE, EKF_UNINITIALIZED, EKF_GPS_GLITCH."""
MAV_PARAM_TYPE_INT32 = 6


@dataclass
class Sample:
    """One LOCAL_POSITION_NED with the ATTITUDE and thrust known when it arrived."""

    at: float
    position: np.ndarray
    velocity: np.ndarray
    attitude: tuple[float, float, float] | None
    thrust_fraction: float | None


@dataclass
class VehicleState:
    """The vehicle as last heard (None: not heard yet)."""

    system_id: int | None = None
    component_id: int | None = None
    autopilot: int | None = None
    custom_mode: int | None = None
    armed: bool = False
    heartbeat_at: float | None = None
    landed_state: int | None = None
    origin: Origin | None = None
    origin_source: str | None = None
    sample: Sample | None = None
    attitude: tuple[float, float, float] | None = None
    thrust_fraction: float | None = None
    estimator_flags: int | None = None
    estimator_kind: str | None = None
    estimator_at: float | None = None
    last_heard: float | None = None
    params: dict[str, tuple[float, int]] = field(default_factory=dict)
    samples: list[Sample] = field(default_factory=list)
    nonfinite: str | None = None
    """The last message refused for a NaN or an infinity in it, in words."""
    nonfinite_at: float | None = None

    def update(self, msg: Any, now: float) -> None:
        """Take one message from the vehicle."""
        kind = msg.get_type()
        handler = getattr(self, "_" + kind.lower(), None)
        if handler is None:
            return
        if self.system_id is not None and msg.get_srcSystem() != self.system_id:
            return
        self.last_heard = now
        handler(msg, now)

    def _heartbeat(self, msg: Any, now: float) -> None:
        if self.component_id is not None and msg.get_srcComponent() != self.component_id:
            return
        self.custom_mode = int(msg.custom_mode)
        self.armed = bool(msg.base_mode & MAV_MODE_FLAG_SAFETY_ARMED)
        self.heartbeat_at = now

    def _extended_sys_state(self, msg: Any, now: float) -> None:
        self.landed_state = int(msg.landed_state)

    def _gps_global_origin(self, msg: Any, now: float) -> None:
        self.origin = Origin(msg.latitude * 1e-7, msg.longitude * 1e-7, msg.altitude * 1e-3)
        self.origin_source = "GPS_GLOBAL_ORIGIN"

    def _home_position(self, msg: Any, now: float) -> None:
        if self.origin_source == "GPS_GLOBAL_ORIGIN":
            return
        self.origin = origin_of_home(
            msg.latitude * 1e-7, msg.longitude * 1e-7, msg.altitude * 1e-3, (msg.x, msg.y, msg.z)
        )
        self.origin_source = "HOME_POSITION"

    def _local_position_ned(self, msg: Any, now: float) -> None:
        position = np.array([msg.x, msg.y, msg.z], float)
        velocity = np.array([msg.vx, msg.vy, msg.vz], float)
        if not (np.all(np.isfinite(position)) and np.all(np.isfinite(velocity))):
            self._nonfinite("LOCAL_POSITION_NED", [*position, *velocity], now)
            return
        self.sample = Sample(now, position, velocity, self.attitude, self.thrust_fraction)
        self.samples.append(self.sample)

    def _attitude(self, msg: Any, now: float) -> None:
        attitude = (float(msg.roll), float(msg.pitch), float(msg.yaw))
        if not all(math.isfinite(a) for a in attitude):
            self._nonfinite("ATTITUDE", list(attitude), now)
            return
        self.attitude = attitude

    def _nonfinite(self, kind: str, values: list[float], now: float) -> None:
        """A message with NaN or infinity in it: kept out of the state, its words kept for
        the executor (an estimator that says NaN is not one to fly a dive on)."""
        shown = ", ".join(f"{v:g}" for v in values)
        self.nonfinite = f"{kind} with non-finite values ({shown})"
        self.nonfinite_at = now

    def _vfr_hud(self, msg: Any, now: float) -> None:
        self.thrust_fraction = float(msg.throttle) / 100.0

    def _estimator_status(self, msg: Any, now: float) -> None:
        self.estimator_flags, self.estimator_kind, self.estimator_at = int(msg.flags), "px4", now

    def _ekf_status_report(self, msg: Any, now: float) -> None:
        self.estimator_flags, self.estimator_kind = int(msg.flags), "ardupilot"
        self.estimator_at = now

    def _param_value(self, msg: Any, now: float) -> None:
        name = msg.param_id if isinstance(msg.param_id, str) else msg.param_id.decode()
        self.params[name.rstrip("\x00")] = (float(msg.param_value), int(msg.param_type))

    @property
    def in_air(self) -> bool:
        return self.landed_state == MAV_LANDED_STATE_IN_AIR

    def estimator_healthy(self) -> bool | None:
        """Whether the estimator's flags say it has what a position setpoint needs (None:
        no estimator status heard)."""
        if self.estimator_flags is None:
            return None
        bad = ESTIMATOR_BAD if self.estimator_kind == "px4" else EKF_BAD
        flags = self.estimator_flags
        return flags & ESTIMATOR_NEEDED == ESTIMATOR_NEEDED and not flags & bad

    def param(self, name: str, bytewise: bool) -> float | None:
        """A parameter's value; PX4 sends integers bytewise in the float (``bytewise``)."""
        if name not in self.params:
            return None
        value, kind = self.params[name]
        if kind == MAV_PARAM_TYPE_INT32 and bytewise:
            return float(struct.unpack("<i", struct.pack("<f", value))[0])
        return value

    def thrust_direction(self) -> np.ndarray | None:
        """The unit thrust vector (NED, up) of the last ATTITUDE (ZYX Euler angles)."""
        if self.attitude is None:
            return None
        roll, pitch, yaw = self.attitude
        cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
        forward, right, up = -sp * cr, sr, cp * cr
        cy, sy = math.cos(yaw), math.sin(yaw)
        return np.array([cy * forward - sy * right, sy * forward + cy * right, -up])
