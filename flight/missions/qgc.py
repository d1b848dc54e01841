"""A QGroundControl ``.plan`` mission: the waypoint fallback of a planned drop.

The items are :mod:`flight.missions.mission`'s: [takeoff], entry,
DO_CHANGE_SPEED, release waypoint, DO_GRIPPER (211, param2 = 0 release),
recovery, [land]. Heights are AMSL (MAV_FRAME_GLOBAL, 0; QGC altitude mode
2, absolute) when the EGM96 geoid is installed or the request gave its
target above mean sea level, and otherwise above the planned home
(MAV_FRAME_GLOBAL_RELATIVE_ALT, 3; altitude mode 1), the ground straight
below the entry point. ``firedrop.heights`` and the file name say which.

QGroundControl shows no free text from a ``.plan``: its ``MissionItem::load``
reads ``type``, ``frame``, ``command``, ``params``, ``autoContinue`` and
``doJumpId`` (a MAVLink mission item holds numbers only), and unknown keys are
dropped. So the warning travels where a QGC user sees it: in the file name
the service gives (``plan-<id>-fallback-untimed-amsl.plan`` or ``-relalt``),
in the items themselves (the altitude mode, a Change Speed item, a Gripper
release), and in full in ``firedrop.note`` for anyone who reads the JSON.
"""

from __future__ import annotations

import json
from typing import Any

from flight.missions.mission import (
    GRIPPER_ACTION_RELEASE,
    MAV_CMD_DO_CHANGE_SPEED,
    MAV_CMD_DO_GRIPPER,
    MAV_CMD_NAV_LAND,
    MAV_CMD_NAV_TAKEOFF,
    MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_GLOBAL,
    MAV_FRAME_GLOBAL_RELATIVE_ALT,
    MAV_FRAME_MISSION,
    SPEED_TYPE_GROUNDSPEED,
    MissionItem,
    MissionOptions,
    build_mission,
    dive_gap,
)
from flight.samples import ExportError
from flight.verdict import of_plan

__all__ = [
    "GRIPPER_ACTION_RELEASE",
    "MAV_CMD_DO_CHANGE_SPEED",
    "MAV_CMD_DO_GRIPPER",
    "MAV_CMD_NAV_LAND",
    "MAV_CMD_NAV_TAKEOFF",
    "MAV_CMD_NAV_WAYPOINT",
    "MAV_FRAME_GLOBAL",
    "MAV_FRAME_GLOBAL_RELATIVE_ALT",
    "MAV_FRAME_MISSION",
    "SPEED_TYPE_GROUNDSPEED",
    "VEHICLE_TYPES",
    "file_name",
    "mav_type",
    "qgc_plan",
]

MAV_AUTOPILOT_PX4 = 12
QGC_ALTITUDE_MODE_RELATIVE = 1
QGC_ALTITUDE_MODE_AMSL = 2
ALTITUDE_MODES = {"relative": QGC_ALTITUDE_MODE_RELATIVE, "amsl": QGC_ALTITUDE_MODE_AMSL}
"""QGroundControlQmlGlobal::AltMode: 0 mixed, 1 relative, 2 absolute (AMSL), 3-4 terrain."""

VEHICLE_TYPES = {
    "quadrotor": 2,
    "coaxial": 3,
    "hexarotor": 13,
    "octorotor": 14,
    "tricopter": 15,
    "dodecarotor": 29,
    "decarotor": 35,
    "generic_multirotor": 43,
}
"""The multicopter MAV_TYPE values a ``.plan`` can name (MAVLink common.xml)."""

DEFAULT_VEHICLE = "hexarotor"
"""The paper's vehicle has six motors (the request schema does not carry a motor count)."""

FALLBACK_NOTE = (
    "FALLBACK ONLY. A waypoint mission cannot reproduce the dive's timing: the "
    "autopilot flies waypoints at its own speeds and accelerations, so the payload "
    "released here will not follow the planned ballistic arc to the target. Fly the "
    "planned drop from the px4_setpoints or ardupilot_guided export (or firedrop "
    "stream). "
)
HEIGHTS_NOTES = {
    "relative": (
        "Heights are relative to the home (MAV_FRAME_GLOBAL_RELATIVE_ALT): the "
        "planned home is the ground below the entry point; arm there, or every height is "
        "off by the difference between where the vehicle armed and that ground."
    ),
    "amsl": (
        "Heights are above mean sea level (MAV_FRAME_GLOBAL, the EGM96 geoid): the "
        "autopilot compares them with its GNSS altitude AMSL, whose receiver may use "
        "another geoid model (EGM2008 differs from EGM96 by up to about a metre)."
    ),
}
QGC_NOTE = FALLBACK_NOTE + HEIGHTS_NOTES["relative"]
"""The note of a relative-height file (kept for readers of the old constant)."""

FILE_NAME = "plan-{id}-fallback-untimed-{heights}.plan"
"""The name the service gives the file: the one warning QGroundControl displays."""
HEIGHTS_IN_NAME = {"relative": "relalt", "amsl": "amsl"}
HOME_ALTITUDES = {
    "amsl": "plannedHomePosition altitude: above mean sea level (EGM96)",
    "ellipsoid": "plannedHomePosition altitude: WGS84 ellipsoidal height, not AMSL (no geoid)",
}


def mav_type(vehicle: str | None) -> int:
    """The MAV_TYPE of a vehicle name (``None``: the paper's hexarotor)."""
    name = DEFAULT_VEHICLE if vehicle is None else vehicle
    if name not in VEHICLE_TYPES:
        raise ExportError(
            "vehicle",
            f"unknown vehicle type {name!r}; use one of {', '.join(VEHICLE_TYPES)}",
            name,
            list(VEHICLE_TYPES),
        )
    return VEHICLE_TYPES[name]


def _item(seq: int, item: MissionItem) -> dict[str, Any]:
    document: dict[str, Any] = {
        "autoContinue": True,
        "command": item.command,
        "doJumpId": seq,
        "frame": item.frame,
        "params": item.params,
        "type": "SimpleItem",
    }
    if item.frame in (MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV_FRAME_GLOBAL):
        document["Altitude"] = item.params[6]
        heights = "amsl" if item.frame == MAV_FRAME_GLOBAL else "relative"
        document["AltitudeMode"] = ALTITUDE_MODES[heights]
        document["AMSLAltAboveTerrain"] = None
    return document


def items_json(items: list[MissionItem]) -> list[dict[str, Any]]:
    """Mission items as a ``.plan`` file's ``mission.items`` (numbered from 1)."""
    return [_item(seq, item) for seq, item in enumerate(items, start=1)]


def file_name(plan_id: str, heights: str) -> str:
    """The service's name for the file, saying it is a fallback and which heights it holds."""
    return FILE_NAME.format(id=plan_id, heights=HEIGHTS_IN_NAME[heights])


def qgc_plan(
    plan: dict[str, Any], vehicle: str | None = None, options: MissionOptions | None = None
) -> str:
    """The ``.plan`` JSON of :func:`flight.missions.mission.build_mission`'s items.

    ``vehicle`` names the MAV_TYPE (``VEHICLE_TYPES``); the default is the
    paper's hexarotor. Needs the request's geodetic target.
    """
    vehicle_type = mav_type(vehicle)
    mission = build_mission(plan, options)
    release = plan.get("release") or {}
    gap = dive_gap(plan, mission)
    document = {
        "fileType": "Plan",
        "version": 1,
        "groundStation": "firedrop",  # QGC requires the key, not its value.
        "mission": {
            "version": 2,
            "firmwareType": MAV_AUTOPILOT_PX4,
            "vehicleType": vehicle_type,
            "globalPlanAltitudeMode": ALTITUDE_MODES[mission.heights],
            "cruiseSpeed": mission.speed_mps,
            "hoverSpeed": mission.speed_mps,
            "items": [_item(seq, item) for seq, item in enumerate(mission.items, start=1)],
            "plannedHomePosition": list(mission.home_lla),
        },
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "rallyPoints": {"points": [], "version": 2},
        "firedrop": {
            "plan_id": plan.get("id"),
            "verdict": of_plan(plan),
            "release_time_s": release.get("time_s"),
            "abort_gate": plan.get("abort_gate"),
            "cannot_fly_the_dive": {k: v for k, v in gap.items() if k != "note"},
            "heights": mission.heights,
            "home": "ground below the entry point",
            "home_altitude": HOME_ALTITUDES[mission.home_alt_datum],
            "home_enu_m": mission.home_enu_m,
            "note": FALLBACK_NOTE + gap["note"] + HEIGHTS_NOTES[mission.heights],
        },
    }
    return json.dumps(document, indent=2)
