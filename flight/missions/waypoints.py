"""An ArduPilot mission file: Mission Planner's and QGC's ``QGC WPL 110`` ``.waypoints``.

The items are :mod:`flight.missions.mission`'s (takeoff, entry, DO_CHANGE_SPEED,
release waypoint, DO_GRIPPER, recovery; land if asked), after the home as item 0
(MAV_FRAME_GLOBAL, its altitude AMSL when known), one
tab-separated line each: ``seq current frame command p1 p2 p3 p4 lat lon alt
autocontinue``. ArduPilot overwrites item 0 with the home where it arms. The
takeoff is always there: Copter will not start AUTO on the ground without a
NAV_TAKEOFF first (``ArduCopter/mode_auto.cpp`` ``ModeAuto::init``: armed, landed and
no takeoff first is "Auto: Missing Takeoff Cmd"); in the air that check does not apply.

Copter runs DO_GRIPPER in ``AP_Mission::start_command_do_gripper``: it ignores
param1 (one gripper) and releases on param2 = GRIPPER_ACTION_RELEASE (0);
without GRIP_ENABLE = 1 the command passes and nothing opens (see
``limits``). DO_CHANGE_SPEED sets WPNAV_SPEED for the legs that follow. A
mission cannot reproduce the dive's timing: fly ``ardupilot_guided`` for
that; this file is the fallback.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from flight.missions.mission import MAV_FRAME_GLOBAL, MissionItem, MissionOptions, build_mission

FILE_NAME = "plan-{id}-fallback-untimed-{heights}.waypoints"
HEIGHTS_IN_NAME = {"relative": "relalt", "amsl": "amsl"}
HEADER = "QGC WPL 110"


def _number(value: float) -> str:
    return repr(float(value)) if value != int(value) else str(int(value))


def _line(seq: int, frame: int, command: int, params: list[float], current: int = 0) -> str:
    fields = [str(seq), str(current), str(frame), str(command), *map(_number, params), "1"]
    return "\t".join(fields)


def file_name(plan_id: str, heights: str) -> str:
    return FILE_NAME.format(id=plan_id, heights=HEIGHTS_IN_NAME[heights])


def waypoints_text(home_lla: tuple[float, float, float], items: list[MissionItem]) -> str:
    """A ``.waypoints`` text of any items: header, the home (item 0), then the items."""
    lat, lon, alt = home_lla
    lines = [HEADER, _line(0, MAV_FRAME_GLOBAL, 16, [0, 0, 0, 0, lat, lon, alt], current=1)]
    for seq, item in enumerate(items, start=1):
        lines.append(_line(seq, item.frame, item.command, item.params))
    return "\n".join(lines) + "\n"


def waypoints_file(plan: dict[str, Any], options: MissionOptions | None = None) -> str:
    """The ``.waypoints`` text: header, home (item 0), then the mission's items."""
    mission = build_mission(plan, replace(options or MissionOptions(), takeoff=True))
    lat, lon, alt = mission.home_lla
    lines = [HEADER, _line(0, MAV_FRAME_GLOBAL, 16, [0, 0, 0, 0, lat, lon, alt], current=1)]
    for seq, item in enumerate(mission.items, start=1):
        lines.append(_line(seq, item.frame, item.command, item.params))
    return "\n".join(lines) + "\n"
