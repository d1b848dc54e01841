"""The waypoint fallback of a planned drop as MAVLink mission items, for QGC and ArduPilot files.

The mission is [takeoff], entry waypoint, MAV_CMD_DO_CHANGE_SPEED (178) to
the planned release ground speed, release waypoint, MAV_CMD_DO_GRIPPER (211,
param2 = 0 release), recovery waypoint, [land]. The planned home is the
ground (the request's terrain plane) straight below the entry point; the
optional takeoff climbs there to the entry height and the optional land
comes down there.

Heights are either above mean sea level (MAV_FRAME_GLOBAL, 0: the EGM96
geoid of :mod:`planner.terrain.geoid`, or the request's own AMSL target) or above
the home (MAV_FRAME_GLOBAL_RELATIVE_ALT, 3: right whatever the geoid is,
provided the vehicle arms at that home). ``heights="amsl"`` needs an AMSL
height; the default takes it when there is one and falls back to relative.
A mission cannot reproduce the dive's timing in either: it is a fallback.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flight.samples import ExportError, geodetic_points, plan_heading, rounded, target_of

MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_NAV_LAND = 21
MAV_CMD_NAV_TAKEOFF = 22
MAV_CMD_DO_CHANGE_SPEED = 178
MAV_CMD_DO_GRIPPER = 211
GRIPPER_ACTION_RELEASE = 0
SPEED_TYPE_GROUNDSPEED = 1
MAV_FRAME_GLOBAL = 0
MAV_FRAME_MISSION = 2
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3
ACCEPTANCE_RADIUS_M = 1.0
HEIGHTS = ("amsl", "relative")


@dataclass(frozen=True)
class MissionOptions:
    """What the caller asks of a mission file: heights (None: AMSL if known), takeoff, land."""

    heights: str | None = None
    takeoff: bool = False
    land: bool = False


@dataclass(frozen=True)
class MissionItem:
    command: int
    frame: int
    params: list[float]  # param1-4, x (lat), y (lon), z (alt) as in MISSION_ITEM.


@dataclass(frozen=True)
class Mission:
    """The items (home not included), the home and the heights they are in."""

    heights: str  # "amsl" or "relative"
    home_lla: tuple[float, float, float]  # Home altitude: AMSL, else ellipsoidal (relative).
    home_enu_m: list[float]
    speed_mps: float
    home_alt_datum: str  # "amsl" (EGM96) or "ellipsoid": what home_lla's altitude is.
    items: list[MissionItem] = field(default_factory=list)


def _checked(plan: dict[str, Any]) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    if target_of(plan) is None:
        raise ExportError(
            "request.target",
            "a mission file needs the target's geodetic position: give "
            '"target": {"lat_deg", "lon_deg", "alt_m"} in the plan request',
        )
    source = plan.get("trajectory") or []
    release = plan.get("release")
    if not source or not release:
        raise ExportError(
            "trajectory", f"plan is {plan.get('status')}: it has no trajectory to export"
        )
    return release, source


def home_enu_m(plan: dict[str, Any], entry_m: np.ndarray) -> np.ndarray:
    """The ground straight below the entry: the terrain plane z = r . (x, y) (DESIGN.md)."""
    terrain = ((plan.get("request") or {}).get("environment") or {}).get("terrain") or {}
    grade = float(terrain.get("grade_percent", 0.0)) / 100.0
    uphill = math.radians(float(terrain.get("uphill_bearing_deg", 0.0)))
    r = grade * np.array([math.sin(uphill), math.cos(uphill)])
    return np.array([entry_m[0], entry_m[1], float(r @ entry_m[:2])])


def _heights(options: MissionOptions, has_amsl: bool) -> str:
    if options.heights is None:
        return "amsl" if has_amsl else "relative"
    if options.heights not in HEIGHTS:
        raise ExportError("heights", f"must be one of {', '.join(HEIGHTS)}", options.heights)
    if options.heights == "amsl" and not has_amsl:
        raise ExportError(
            "heights",
            "AMSL heights need the EGM96 geoid (install Debian's proj-data) or a target "
            'given above mean sea level ("alt_datum": "amsl"); ask for heights=relative',
            "amsl",
            list(HEIGHTS),
        )
    return options.heights


def resolved_heights(plan: dict[str, Any], options: MissionOptions | None = None) -> str:
    """The heights a mission of this plan holds: "amsl" or "relative" (for its file name)."""
    from planner.terrain import geoid

    target = target_of(plan) or {}
    has_amsl = geoid.available() or target.get("alt_datum") == "amsl"
    return _heights(options or MissionOptions(), has_amsl)


def build_mission(plan: dict[str, Any], options: MissionOptions | None = None) -> Mission:
    """The fallback mission of a plan with a geodetic target (see the module docstring)."""
    options = options or MissionOptions()
    release, source = _checked(plan)
    heading = rounded(plan_heading(plan), 3)
    entry = np.asarray(
        (plan.get("entry") or {}).get("position_m") or source[0]["position_m"], dtype=float
    )
    home = home_enu_m(plan, entry)
    points = np.array([home, entry, release["position_m"], source[-1]["position_m"]], dtype=float)
    lla = geodetic_points(plan, points)
    assert lla is not None  # _checked: there is a target.
    heights = _heights(options, lla.alt_amsl_m is not None)
    if heights == "amsl":
        assert lla.alt_amsl_m is not None
        frame, alt = MAV_FRAME_GLOBAL, lla.alt_amsl_m
        home_height, home_datum = float(alt[0]), "amsl"
    else:
        frame, alt = MAV_FRAME_GLOBAL_RELATIVE_ALT, points[:, 2] - home[2]
        # The home's own height: AMSL when known (QGC reads it so), else ellipsoidal.
        home_alt = lla.alt_amsl_m if lla.alt_amsl_m is not None else lla.alt_ellipsoid_m
        assert home_alt is not None
        home_height = float(home_alt[0])
        home_datum = "amsl" if lla.alt_amsl_m is not None else "ellipsoid"
    home_lla = (rounded(lla.lat_deg[0], 9), rounded(lla.lon_deg[0], 9), rounded(home_height, 3))

    def at(k: int, command: int = MAV_CMD_NAV_WAYPOINT, up_to: int | None = None) -> MissionItem:
        # params: hold s, acceptance radius m, pass radius m, yaw deg, lat, lon, alt.
        z = rounded(alt[k if up_to is None else up_to], 3)
        position = [rounded(lla.lat_deg[k], 9), rounded(lla.lon_deg[k], 9), z]
        first = [0.0, ACCEPTANCE_RADIUS_M, 0.0] if command == MAV_CMD_NAV_WAYPOINT else [0.0] * 3
        return MissionItem(command, frame, [*first, heading, *position])

    speed = rounded(max(float(np.linalg.norm(np.asarray(release["velocity_mps"])[:2])), 1.0), 2)
    # DO_CHANGE_SPEED: speed type, m/s, throttle (-1: unchanged), 0: absolute.
    change_speed = MissionItem(
        MAV_CMD_DO_CHANGE_SPEED, MAV_FRAME_MISSION, [SPEED_TYPE_GROUNDSPEED, speed, -1, 0, 0, 0, 0]
    )
    # DO_GRIPPER: gripper instance (ArduPilot ignores it), action 0 = release.
    gripper = MissionItem(
        MAV_CMD_DO_GRIPPER, MAV_FRAME_MISSION, [1, GRIPPER_ACTION_RELEASE, 0, 0, 0, 0, 0]
    )
    items = [at(1), change_speed, at(2), gripper, at(3)]
    if options.takeoff:
        items.insert(0, at(0, MAV_CMD_NAV_TAKEOFF, up_to=1))  # Climb at home to the entry height.
    if options.land:
        items.append(at(0, MAV_CMD_NAV_LAND))  # Back to the home, down to its ground.
    return Mission(
        heights=heights,
        home_lla=home_lla,
        home_enu_m=[rounded(v, 3) for v in home],
        speed_mps=speed,
        home_alt_datum=home_datum,
        items=items,
    )


def dive_gap(plan: dict[str, Any], mission: Mission) -> dict[str, Any]:
    """What the mission cannot fly of the planned dive, as figures: its one speed between
    its few waypoints against the dive's peak and release speeds (the reason a mission is
    only a fallback), with the same in words under ``note``."""
    release = plan.get("release") or {}
    velocity = [float(v) for v in release.get("velocity_mps") or (0.0, 0.0, 0.0)]
    release_speed = math.hypot(*velocity)
    peak = plan.get("peak_horizontal_speed_mps")
    waypoints = sum(1 for item in mission.items if item.command == MAV_CMD_NAV_WAYPOINT)
    peak_words = "" if peak is None else f" peaks at {peak:.1f} m/s horizontal and"
    note = (
        f"This mission flies {mission.speed_mps:.1f} m/s (DO_CHANGE_SPEED) along "
        f"{waypoints} waypoints; the planned dive{peak_words} releases at "
        f"{release_speed:.1f} m/s over the ground, "
        f"{float(release.get('height_above_terrain_m', float('nan'))):.1f} m above the terrain, "
        "on a path between them that no waypoint holds: the payload will not reach the "
        "target as planned. "
    )
    return {
        "mission_speed_mps": mission.speed_mps,
        "waypoints": waypoints,
        "planned_peak_horizontal_speed_mps": peak,
        "planned_release_speed_mps": rounded(release_speed, 3),
        "note": note,
    }
