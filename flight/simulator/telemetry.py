"""The messages a simulated vehicle sends, each at its own interval, and on request.

Both stacks stream HEARTBEAT at 1 Hz and the position, attitude and HUD at the
link's rates; MAV_CMD_SET_MESSAGE_INTERVAL (511) changes a stream's interval
(param2 in microseconds, -1 off, 0 the default) and MAV_CMD_REQUEST_MESSAGE
(512) sends one message now (MAVLink's message interval and request
microservices; both stacks implement them). The estimator's health is
ESTIMATOR_STATUS on PX4 (``src/modules/mavlink/streams/ESTIMATOR_STATUS.hpp``) and
EKF_STATUS_REPORT on ArduPilot (``AP_NavEKF3_core::send_status_report``). VFR_HUD's
throttle is the collective thrust in percent of its maximum on both
(``streams/VFR_HUD.hpp``; ArduPilot ``GCS_MAVLINK::send_vfr_hud``, the motors' throttle).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from flight.mavlink.modes import PX4, StackModes

HEARTBEAT = 0
ATTITUDE = 30
LOCAL_POSITION_NED = 32
GLOBAL_POSITION_INT = 33
GPS_GLOBAL_ORIGIN = 49
AUTOPILOT_VERSION = 148
EKF_STATUS_REPORT = 193
ESTIMATOR_STATUS = 230
HOME_POSITION = 242
EXTENDED_SYS_STATE = 245
VFR_HUD = 74

MAV_TYPE_HEXAROTOR = 13
MAV_STATE_ACTIVE = 4
MAV_LANDED_STATE_IN_AIR = 2
ESTIMATOR_HEALTHY = 1 | 2 | 4 | 8 | 16 | 32
"""ATTITUDE, VELOCITY_HORIZ, VELOCITY_VERT, POS_HORIZ_REL, POS_HORIZ_ABS, POS_VERT_ABS:
the same bits in ESTIMATOR_STATUS_FLAGS (PX4) and EKF_STATUS_FLAGS (ArduPilot)."""
ESTIMATOR_GPS_GLITCH = 1024
EKF_GPS_GLITCH = 32768
CAPABILITIES = 4 | 8 | 64 | 128 | 256 | 8192
"""MAV_PROTOCOL_CAPABILITY: MISSION_INT, PARAM_FLOAT, COMMAND_INT, POSITION_TARGET_LOCAL_NED,
POSITION_TARGET_GLOBAL_INT, MAVLINK2; plus the stack's parameter encoding."""


@dataclass
class View:
    """What the messages say of the vehicle now."""

    time_s: float
    x: np.ndarray
    yaw_rad: float
    roll_rad: float
    pitch_rad: float
    custom_mode: int
    base_mode: int
    thrust_fraction: float
    estimator_ok: bool
    origin: tuple[float, float, float]


def default_intervals(telemetry_hz: float) -> dict[int, float]:
    fast = 1.0 / telemetry_hz
    return {
        HEARTBEAT: 1.0,
        LOCAL_POSITION_NED: fast,
        ATTITUDE: fast,
        VFR_HUD: fast,
        GLOBAL_POSITION_INT: 0.2,
        EXTENDED_SYS_STATE: 1.0,
        ESTIMATOR_STATUS: 0.5,
        EKF_STATUS_REPORT: 0.5,
        GPS_GLOBAL_ORIGIN: 2.0,
        HOME_POSITION: 2.0,
    }


class Telemetry:
    """The streams' schedule and the message builders of one vehicle."""

    def __init__(self, modes: StackModes, telemetry_hz: float) -> None:
        self.modes = modes
        self.defaults = default_intervals(telemetry_hz)
        estimator = EKF_STATUS_REPORT if modes.stack != PX4 else ESTIMATOR_STATUS
        self.defaults.pop(ESTIMATOR_STATUS if estimator == EKF_STATUS_REPORT else EKF_STATUS_REPORT)
        self.interval = dict(self.defaults)
        self.next_due = {msg_id: 0.0 for msg_id in self.interval}

    def set_interval(self, msg_id: int, interval_us: float) -> bool:
        """MAV_CMD_SET_MESSAGE_INTERVAL: -1 stops the stream, 0 restores the default."""
        if msg_id not in self.defaults and interval_us >= 0 and msg_id not in self.interval:
            return False
        if interval_us < 0:
            self.interval.pop(msg_id, None)
        elif interval_us == 0:
            self.interval[msg_id] = self.defaults[msg_id]
        else:
            self.interval[msg_id] = interval_us * 1e-6
        self.next_due[msg_id] = 0.0
        return True

    def due(self, now: float) -> list[int]:
        out = []
        for msg_id, interval in self.interval.items():
            if now >= self.next_due.get(msg_id, 0.0):
                out.append(msg_id)
                self.next_due[msg_id] = max(self.next_due.get(msg_id, 0.0) + interval, now)
        return out

    def next_time(self) -> float:
        return min((self.next_due[m] for m in self.interval), default=math.inf)

    def send(self, mav: Any, msg_id: int, view: View) -> bool:
        """Send message ``msg_id`` of ``view``; False if this vehicle has no such message."""
        sender = _SENDERS.get(msg_id)
        if sender is None:
            return False
        sender(self, mav, view)
        return True

    def heartbeat(self, mav: Any, view: View) -> None:
        mav.heartbeat_send(
            MAV_TYPE_HEXAROTOR,
            self.modes.autopilot,
            view.base_mode,
            view.custom_mode,
            MAV_STATE_ACTIVE,
        )

    def local_position(self, mav: Any, view: View) -> None:
        x = view.x
        mav.local_position_ned_send(_boot_ms(view), *(float(v) for v in x[:6]))

    def attitude(self, mav: Any, view: View) -> None:
        mav.attitude_send(_boot_ms(view), view.roll_rad, view.pitch_rad, view.yaw_rad, 0, 0, 0)

    def vfr_hud(self, mav: Any, view: View) -> None:
        v = view.x[3:6]
        heading = int(round(math.degrees(view.yaw_rad))) % 360
        throttle = int(round(100.0 * view.thrust_fraction))
        speed = float(math.hypot(v[0], v[1]))
        mav.vfr_hud_send(speed, speed, heading, throttle, -float(view.x[2]), -float(v[2]))

    def extended_sys_state(self, mav: Any, view: View) -> None:
        mav.extended_sys_state_send(0, MAV_LANDED_STATE_IN_AIR)

    def estimator(self, mav: Any, view: View) -> None:
        if self.modes.stack == PX4:
            flags = ESTIMATOR_HEALTHY if view.estimator_ok else (1 | 2 | 4 | ESTIMATOR_GPS_GLITCH)
            mav.estimator_status_send(
                int(view.time_s * 1e6), flags, 0.1, 0.1, 0.1, 0, 0, 0, 0.5, 0.8
            )
        else:
            flags = ESTIMATOR_HEALTHY if view.estimator_ok else (1 | 2 | 4 | EKF_GPS_GLITCH)
            mav.ekf_status_report_send(flags, 0.1, 0.1, 0.1, 0.1, 0.0)

    def origin(self, mav: Any, view: View) -> None:
        lat, lon, alt = view.origin
        mav.gps_global_origin_send(int(lat * 1e7), int(lon * 1e7), int(alt * 1e3), 0)

    def home(self, mav: Any, view: View) -> None:
        lat, lon, alt = view.origin
        q = [1.0, 0.0, 0.0, 0.0]
        mav.home_position_send(int(lat * 1e7), int(lon * 1e7), int(alt * 1e3), 0, 0, 0, q, 0, 0, 0)

    def global_position(self, mav: Any, view: View) -> None:
        import pymap3d

        lat0, lon0, alt0 = view.origin
        n, e, d = (float(v) for v in view.x[:3])
        lat, lon, alt = pymap3d.ned2geodetic(n, e, d, lat0, lon0, alt0)
        vn, ve, vd = (int(round(100 * float(v))) for v in view.x[3:6])
        heading = int(round(math.degrees(view.yaw_rad) * 100)) % 36000
        mav.global_position_int_send(
            _boot_ms(view),
            int(lat * 1e7),
            int(lon * 1e7),
            int(alt * 1e3),
            int(-d * 1e3),
            vn,
            ve,
            vd,
            heading,
        )

    def autopilot_version(self, mav: Any, view: View) -> None:
        encoding = 4096 if self.modes.stack == PX4 else 2048  # PARAM_ENCODE_BYTEWISE / C_CAST
        mav.autopilot_version_send(
            CAPABILITIES | encoding, 0, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0, 0
        )


def _boot_ms(view: View) -> int:
    return int(view.time_s * 1e3) & 0xFFFFFFFF


_SENDERS = {
    HEARTBEAT: Telemetry.heartbeat,
    LOCAL_POSITION_NED: Telemetry.local_position,
    ATTITUDE: Telemetry.attitude,
    VFR_HUD: Telemetry.vfr_hud,
    EXTENDED_SYS_STATE: Telemetry.extended_sys_state,
    ESTIMATOR_STATUS: Telemetry.estimator,
    EKF_STATUS_REPORT: Telemetry.estimator,
    GPS_GLOBAL_ORIGIN: Telemetry.origin,
    HOME_POSITION: Telemetry.home,
    GLOBAL_POSITION_INT: Telemetry.global_position,
    AUTOPILOT_VERSION: Telemetry.autopilot_version,
}
