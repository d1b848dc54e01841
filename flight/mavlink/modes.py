"""The flight stacks' mode conventions: how a heartbeat names the mode and DO_SET_MODE asks for one.

PX4 packs its mode into ``custom_mode``: main mode in bits 16-23, sub mode in
bits 24-31 (``src/modules/commander/px4_custom_mode.h``, ``union px4_custom_mode``);
OFFBOARD is main mode 6, Hold is AUTO (4) with sub mode LOITER (3).
MAV_CMD_DO_SET_MODE takes param1 = MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, param2 the main
and param3 the sub mode (``Commander::handle_command``, VEHICLE_CMD_DO_SET_MODE).

ArduPilot Copter's ``custom_mode`` is the mode number of ``ArduCopter/mode.h``
(``enum class Number``: STABILIZE 0, ALT_HOLD 2, AUTO 3, GUIDED 4, LOITER 5, RTL 6,
LAND 9, POSHOLD 16, BRAKE 17); DO_SET_MODE takes param1 = CUSTOM_MODE_ENABLED and
param2 the number (``GCS_MAVLINK::handle_command_do_set_mode``).
"""

from __future__ import annotations

from dataclasses import dataclass

PX4 = "px4"
ARDUPILOT = "ardupilot"
STACKS = (PX4, ARDUPILOT)

MAV_AUTOPILOT_ARDUPILOTMEGA = 3
MAV_AUTOPILOT_PX4 = 12
MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1
MAV_MODE_FLAG_GUIDED_ENABLED = 8
MAV_MODE_FLAG_STABILIZE_ENABLED = 16
MAV_MODE_FLAG_SAFETY_ARMED = 128

PX4_MODES: dict[str, tuple[int, int]] = {
    "MANUAL": (1, 0),
    "ALTCTL": (2, 0),
    "POSCTL": (3, 0),
    "AUTO_TAKEOFF": (4, 2),
    "AUTO_LOITER": (4, 3),
    "AUTO_MISSION": (4, 4),
    "AUTO_RTL": (4, 5),
    "AUTO_LAND": (4, 6),
    "ACRO": (5, 0),
    "OFFBOARD": (6, 0),
    "STABILIZED": (7, 0),
}
"""PX4 mode name -> (main mode, sub mode), ``px4_custom_mode.h``."""

COPTER_MODES: dict[str, int] = {
    "STABILIZE": 0,
    "ACRO": 1,
    "ALT_HOLD": 2,
    "AUTO": 3,
    "GUIDED": 4,
    "LOITER": 5,
    "RTL": 6,
    "CIRCLE": 7,
    "LAND": 9,
    "POSHOLD": 16,
    "BRAKE": 17,
    "SMART_RTL": 21,
}
"""ArduPilot Copter mode name -> number, ``ArduCopter/mode.h``."""


@dataclass(frozen=True)
class StackModes:
    """One flight stack's modes: the one the drop is flown in, the hold, and the encoding."""

    stack: str
    autopilot: int
    flight_mode: str
    hold_mode: str

    def custom_mode(self, name: str) -> int:
        """HEARTBEAT.custom_mode of the mode ``name``; KeyError if the stack has no such mode."""
        if self.stack == PX4:
            main, sub = PX4_MODES[name]
            return (main << 16) | (sub << 24)
        return COPTER_MODES[name]

    def name(self, custom_mode: int) -> str:
        """The mode's name from HEARTBEAT.custom_mode (``MODE(<number>)`` if unknown)."""
        if self.stack == PX4:
            main, sub = (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF
            for name, (m, s) in PX4_MODES.items():
                if m == main and (s == sub or s == 0 and main != 4):
                    return name
            return f"MODE({main}.{sub})"
        for name, number in COPTER_MODES.items():
            if number == custom_mode:
                return name
        return f"MODE({custom_mode})"

    def set_mode_params(self, name: str) -> tuple[float, float, float]:
        """MAV_CMD_DO_SET_MODE params 1-3 that ask for the mode ``name``."""
        if self.stack == PX4:
            main, sub = PX4_MODES[name]
            return float(MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), float(main), float(sub)
        return float(MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), float(COPTER_MODES[name]), 0.0

    def mode_of_command(self, param1: float, param2: float, param3: float) -> str | None:
        """The mode a DO_SET_MODE asks for, or None (no custom mode, or an unknown one)."""
        if not int(param1) & MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            return None
        if self.stack == PX4:
            for name, (main, sub) in PX4_MODES.items():
                if main == int(param2) and sub == int(param3):
                    return name
            return None
        for name, number in COPTER_MODES.items():
            if number == int(param2):
                return name
        return None


def stack_modes(stack: str) -> StackModes:
    """The modes of ``stack`` (``px4`` or ``ardupilot``)."""
    if stack == PX4:
        return StackModes(PX4, MAV_AUTOPILOT_PX4, "OFFBOARD", "AUTO_LOITER")
    if stack == ARDUPILOT:
        return StackModes(ARDUPILOT, MAV_AUTOPILOT_ARDUPILOTMEGA, "GUIDED", "LOITER")
    raise ValueError(f"unknown flight stack {stack!r}; use one of {', '.join(STACKS)}")
