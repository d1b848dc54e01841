"""Each vehicle's whole sortie as one mission: a QGC ``.plan`` or an ArduPilot ``.waypoints``.

Per trip: take-off at the base to the drop's entry height, the drop's own fallback
items (``flight.missions.mission.build_mission``: entry, DO_CHANGE_SPEED, release
waypoint, DO_GRIPPER, recovery), then back over the base and NAV_LAND there. The
refill is on the ground: after it the crew arms and continues the mission, which
resumes at the next trip's take-off. Heights are relative to the base
(MAV_FRAME_GLOBAL_RELATIVE_ALT): a drop's items, relative to the ground below its
entry, are moved by that ground's height above the base on the site's plane. Like any
mission this is a fallback: it cannot fly the dive's timing (docs/flying.md).
"""

from __future__ import annotations

import json
from dataclasses import replace
from typing import Any

import numpy as np

from flight.missions.mission import (
    MAV_CMD_NAV_LAND,
    MAV_CMD_NAV_TAKEOFF,
    MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT,
    MissionItem,
    MissionOptions,
    build_mission,
    home_enu_m,
)
from flight.missions.qgc import ALTITUDE_MODES, MAV_AUTOPILOT_PX4, items_json, mav_type
from flight.missions.waypoints import waypoints_text
from flight.samples import ExportError
from planner.terrain.coordinates import Origin
from sortie.layout import unit
from sortie.line import LocalLine


class MissionError(ValueError):
    def __init__(self, loc: str, message: str):
        super().__init__(f"{loc}: {message}")
        self.loc, self.message = loc, message


def _plane(sortie: dict[str, Any]) -> np.ndarray:
    terrain = sortie["request"]["environment"]["terrain"]
    return terrain["grade_percent"] / 100.0 * unit(terrain["uphill_bearing_deg"])


def _at(command: int, lat: float, lon: float, alt: float) -> MissionItem:
    first = [0.0, 1.0, 0.0] if command == MAV_CMD_NAV_WAYPOINT else [0.0] * 3
    return MissionItem(command, MAV_FRAME_GLOBAL_RELATIVE_ALT, [*first, 0.0, lat, lon, alt])


def _trip(
    plan: dict[str, Any], base: dict[str, float], lift_m: float
) -> tuple[list[MissionItem], float]:
    """One trip's items and its cruise height above the base."""
    mission = build_mission(plan, MissionOptions(heights="relative"))
    items = [
        replace(item, params=[*item.params[:6], round(item.params[6] + lift_m, 3)])
        if item.frame == MAV_FRAME_GLOBAL_RELATIVE_ALT
        else item
        for item in mission.items
    ]
    height = items[0].params[6]
    lat, lon = base["lat_deg"], base["lon_deg"]
    return (
        [
            _at(MAV_CMD_NAV_TAKEOFF, lat, lon, height),
            *items,
            _at(MAV_CMD_NAV_WAYPOINT, lat, lon, height),
            _at(MAV_CMD_NAV_LAND, lat, lon, 0.0),
        ],
        height,
    )


def vehicle_items(
    sortie: dict[str, Any], plans: dict[str, dict[str, Any]], vehicle: str
) -> tuple[list[MissionItem], list[int], dict[str, float]]:
    """The vehicle's items, the item number each trip starts at, and its base."""
    spec = next((v for v in sortie["request"]["vehicles"] if v["name"] == vehicle), None)
    if spec is None:
        names = ", ".join(v["name"] for v in sortie["request"]["vehicles"])
        raise MissionError("vehicle", f"is not one of this sortie's vehicles ({names})")
    flown = [
        d
        for d in sorted(sortie["drops"], key=lambda d: d["trip"])
        if d["vehicle"] == vehicle and d["status"] == "optimal" and d["plan_id"] in plans
    ]
    if not flown:
        raise MissionError("vehicle", f"{vehicle!r} flies no planned drop in this sortie")

    origin = sortie["origin"]
    frame = LocalLine(Origin(origin["lat_deg"], origin["lon_deg"]), np.zeros((2, 2)), False)
    base = spec["base"]
    r = _plane(sortie)
    base_z = float(r @ frame.to_local(base["lat_deg"], base["lon_deg"]))
    items: list[MissionItem] = []
    starts = []
    for drop in flown:
        plan = plans[drop["plan_id"]]
        target_xy = frame.to_local(drop["target"]["lat_deg"], drop["target"]["lon_deg"])
        entry = np.asarray(
            (plan.get("entry") or {}).get("position_m") or plan["trajectory"][0]["position_m"]
        )
        home = home_enu_m(plan, entry)
        lift = float(r @ (target_xy + home[:2])) - base_z
        try:
            trip, _ = _trip(plan, base, lift)
        except ExportError as exc:
            raise MissionError(exc.args[0] if exc.args else "plan", str(exc)) from None
        starts.append(len(items) + 1)
        items.extend(trip)
    return items, starts, base


def sortie_mission_file(
    sortie: dict[str, Any], plans: dict[str, dict[str, Any]], vehicle: str, format: str
) -> tuple[str, str]:
    """(file name, text) of the vehicle's whole sortie in ``format`` (qgc, ardupilot_waypoints)."""
    items, starts, base = vehicle_items(sortie, plans, vehicle)
    home = (base["lat_deg"], base["lon_deg"], 0.0)
    stem = f"sortie-{sortie.get('id') or 'local'}-{vehicle}-fallback-untimed-relalt"
    if format == "ardupilot_waypoints":
        return f"{stem}.waypoints", waypoints_text(home, items)
    document = {
        "fileType": "Plan",
        "version": 1,
        "groundStation": "firedrop",
        "mission": {
            "version": 2,
            "firmwareType": MAV_AUTOPILOT_PX4,
            "vehicleType": mav_type(None),
            "globalPlanAltitudeMode": ALTITUDE_MODES["relative"],
            "cruiseSpeed": next(
                v["cruise_speed_mps"] for v in sortie["request"]["vehicles"] if v["name"] == vehicle
            ),
            "hoverSpeed": 5.0,
            "items": items_json(items),
            "plannedHomePosition": list(home),
        },
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "rallyPoints": {"points": [], "version": 2},
        "firedrop": {
            "sortie_id": sortie.get("id"),
            "vehicle": vehicle,
            "trip_starts": starts,
            "note": "One take-off, drop and landing at the base per trip; after each refill "
            "arm and continue: the mission resumes at the next trip's take-off (trip_starts). "
            "A fallback: a mission cannot fly the dive's timing. Heights relative to the base.",
        },
    }
    return f"{stem}.plan", json.dumps(document, indent=2)
