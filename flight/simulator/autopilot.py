"""Each stack's documented rules the executor meets: modes, setpoint streams, timeouts, ACKs.

PX4 (v1.15):

- OFFBOARD is entered only while the offboard signal is there: a setpoint newer
  than ``COM_OF_LOSS_T`` (``HealthAndArmingChecks/checks/offboardCheck.cpp``), from a
  stream of more than 2 Hz ("The vehicle must be already be receiving a stream of
  target setpoints (>2Hz) before this mode can be engaged", docs ``flight_modes/offboard.md``);
  otherwise DO_SET_MODE is answered MAV_RESULT_TEMPORARILY_REJECTED
  (``Commander::handle_command``: TRANSITION_DENIED).
- In OFFBOARD a setpoint older than ``COM_OF_LOSS_T`` (default 1.0 s,
  ``commander/commander_params.yaml``) is the offboard loss failsafe: the vehicle
  holds (Hold while ``COM_FAIL_ACT_T`` runs, then ``COM_OBL_RC_ACT``; here it stays in Hold).
- Setpoints are taken in any mode and flown in OFFBOARD only
  (``MavlinkReceiver::handle_message_set_position_target_local_ned``).

ArduPilot (Copter 4.5):

- GUIDED needs no stream to be entered; SET_POSITION_TARGET_LOCAL_NED is taken only in a
  guided mode (``GCS_MAVLINK_Copter::handle_message_set_position_target_local_ned``);
  a refused mode is MAV_RESULT_FAILED (``GCS_MAVLINK::_set_mode_common``).
- With position, velocity and acceleration, GUIDED runs ``posvelaccel_control_run``
  (``ArduCopter/mode_guided.cpp``): after ``GUID_TIMEOUT`` (3 s) without an update the
  velocity and acceleration targets are zeroed and the position target held.

Both: every other mode here (Hold, POSCTL, LOITER, BRAKE, ...) holds position at the
stopping point reached from where it was entered.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from flight.mavlink.modes import PX4, StackModes, stack_modes
from flight.simulator.config import SimConfig
from flight.simulator.controller import Limits, Setpoint

MAV_RESULT_ACCEPTED = 0
MAV_RESULT_TEMPORARILY_REJECTED = 1
MAV_RESULT_DENIED = 2
MAV_RESULT_UNSUPPORTED = 3
MAV_RESULT_FAILED = 4
MAV_RESULT_IN_PROGRESS = 5

IGNORE_POSITION = 0b111
IGNORE_VELOCITY = 0b111 << 3
IGNORE_ACCELERATION = 0b111 << 6
IGNORE_YAW = 1024
OFFBOARD_MIN_RATE_HZ = 2.0
MAX_TILT_DEG = 89.0
XY_MARGIN = 0.3
"""ArduPilot's share of thrust kept for the horizontal: PX4's MPC_THR_XY_MARG default."""


def setpoint_of(type_mask: int, fields: tuple[float, ...]) -> Setpoint:
    """The Setpoint of SET_POSITION_TARGET_LOCAL_NED's type_mask and x..afz, yaw fields."""
    x = np.array(fields[0:3], float)
    v = np.array(fields[3:6], float)
    a = np.array(fields[6:9], float)
    return Setpoint(
        None if type_mask & IGNORE_POSITION else x,
        None if type_mask & IGNORE_VELOCITY else v,
        None if type_mask & IGNORE_ACCELERATION else a,
        None if type_mask & IGNORE_YAW else float(fields[9]),
    )


@dataclass
class Autopilot:
    """The mode, the stream of setpoints and the hold of one simulated vehicle."""

    config: SimConfig
    mode: str = ""
    mode_since: float = 0.0
    flight_mode_entered: float | None = None
    setpoint: Setpoint | None = None
    setpoint_at: float = -math.inf
    hold_at: np.ndarray | None = None
    stream: deque = field(default_factory=lambda: deque(maxlen=64))
    modes: StackModes = field(init=False)

    def __post_init__(self) -> None:
        self.modes = stack_modes(self.config.stack)
        self.mode = self.config.mode or self.modes.hold_mode
        self.params = self.config.parameters()

    def in_flight_mode(self) -> bool:
        return self.mode == self.modes.flight_mode

    def on_setpoint(self, now: float, sp: Setpoint) -> bool:
        """Take a setpoint (ArduPilot only in GUIDED); whether it was taken."""
        if self.config.stack != PX4 and not self.in_flight_mode():
            return False
        self.setpoint, self.setpoint_at = sp, now
        self.stream.append(now)
        return True

    def offboard_signal(self, now: float) -> bool:
        """PX4's offboard signal: a setpoint within COM_OF_LOSS_T from a stream above 2 Hz."""
        loss = float(self.params["COM_OF_LOSS_T"])
        recent = [t for t in self.stream if now - t <= 1.0]
        return now - self.setpoint_at <= loss and len(recent) >= OFFBOARD_MIN_RATE_HZ

    def request_mode(self, now: float, name: str | None, x: np.ndarray) -> int:
        """DO_SET_MODE's MAV_RESULT for the mode ``name`` (None: not a mode of this stack)."""
        refused = MAV_RESULT_TEMPORARILY_REJECTED if self.config.stack == PX4 else MAV_RESULT_FAILED
        if name is None:
            return MAV_RESULT_ACCEPTED if self.config.stack == PX4 else MAV_RESULT_FAILED
        if name == self.modes.flight_mode:
            if self.config.faults.refuse_mode:
                return refused
            if self.config.stack == PX4 and not self.offboard_signal(now):
                return refused
        self.enter(now, name, x)
        return MAV_RESULT_ACCEPTED

    def enter(self, now: float, name: str, x: np.ndarray) -> None:
        if name == self.mode:
            return
        self.mode, self.mode_since = name, now
        self.hold_at = x[:3] + 0.4 * x[3:6] if name != self.modes.flight_mode else None
        if name == self.modes.flight_mode:
            self.flight_mode_entered = self.flight_mode_entered or now
            if self.config.stack != PX4:
                self.setpoint = None  # GUIDED starts from a stop, until a setpoint arrives

    def active(self, now: float, x: np.ndarray) -> tuple[Setpoint, str | None]:
        """The setpoint flown now and a failsafe's new mode (None: no change)."""
        if self.in_flight_mode():
            age = now - self.setpoint_at
            if self.config.stack == PX4 and age > float(self.params["COM_OF_LOSS_T"]):
                return self._hold(x), self.modes.hold_mode
            if self.setpoint is None:
                return self._hold(x), None
            if self.config.stack != PX4 and age > float(self.params["GUID_TIMEOUT"]):
                sp = self.setpoint
                return Setpoint(sp.position, np.zeros(3), np.zeros(3), sp.yaw_rad), None
            return self.setpoint, None
        return self._hold(x), None

    def _hold(self, x: np.ndarray) -> Setpoint:
        if self.hold_at is None:
            self.hold_at = x[:3] + 0.4 * x[3:6]
        return Setpoint(self.hold_at, np.zeros(3), np.zeros(3))

    def limits(self) -> Limits:
        """The controller's caps from the stack's parameters."""
        p, thrust = self.params, self.config.max_thrust_n
        if self.config.stack == PX4:
            return Limits(
                math.radians(min(float(p["MPC_TILTMAX_AIR"]), MAX_TILT_DEG)),
                float(p["MPC_THR_MIN"]) * thrust,
                float(p["MPC_THR_MAX"]) * thrust,
                float(p["MPC_XY_VEL_MAX"]),
                float(p["MPC_Z_VEL_MAX_UP"]),
                float(p["MPC_Z_VEL_MAX_DN"]),
                xy_margin_n=float(p["MPC_THR_XY_MARG"]) * thrust,
            )
        angle = float(p["PSC_ANGLE_MAX"]) or float(p["ANGLE_MAX"]) / 100.0
        return Limits(
            math.radians(min(angle, MAX_TILT_DEG)),
            0.0,
            thrust,
            float(p["WPNAV_SPEED"]) / 100.0,
            float(p["WPNAV_SPEED_UP"]) / 100.0,
            float(p["WPNAV_SPEED_DN"]) / 100.0,
            float(p["WPNAV_ACCEL"]) / 100.0,
            float(p["WPNAV_ACCEL_Z"]) / 100.0,
            xy_margin_n=XY_MARGIN * thrust,
        )
