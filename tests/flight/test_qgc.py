"""The QGroundControl ``.plan`` fallback, read back as QGC and pymavlink's mission loader read it.

A synthetic dive over sloped terrain, so "relative to the home" has a
non-trivial answer: the home is the ground below the entry point, and every
waypoint's height is its ENU height minus the home's.
"""

from __future__ import annotations

import json
import math
import typing

import numpy as np
import pymap3d
import pytest
from egm96_grid import undulation_m
from flight_stack_plans import dive_plan
from pymavlink import mavutil, mavwp
from pymavlink.dialects.v20 import common as mavlink

from flight.exports import export
from flight.missions import qgc
from flight.missions.mission import MissionOptions
from flight.samples import ExportError
from server.api.routes.trajectory import Vehicle

TARGET = {"lat_deg": -33.86, "lon_deg": 151.2, "alt_m": 42.0}
RELATIVE = MissionOptions(heights="relative")
TERRAIN = {"grade_percent": 20.0, "uphill_bearing_deg": 90.0}  # Rising to the east.


def _plan(**overrides) -> dict:
    """The dive with a target, terrain, and its release taken from its own trajectory."""
    plan = dive_plan(**overrides)
    t = np.array([s["t_s"] for s in plan["trajectory"]])
    at = plan["release"]["time_s"]
    for key in ("position_m", "velocity_mps"):
        values = np.array([s[key] for s in plan["trajectory"]])
        plan["release"][key] = [float(np.interp(at, t, values[:, i])) for i in range(3)]
    plan["request"] = {"target": TARGET, "environment": {"terrain": TERRAIN}}
    return plan


def _items(document: dict, tmp_path) -> list:
    """The mission as pymavlink's MAVWPLoader reads a QGC WPL 110 file of it (home first)."""
    lat, lon, alt = document["mission"]["plannedHomePosition"]
    lines = ["QGC WPL 110", f"0\t1\t0\t16\t0\t0\t0\t0\t{lat!r}\t{lon!r}\t{alt!r}\t1"]
    for seq, item in enumerate(document["mission"]["items"], start=1):
        fields = [
            seq,
            0,
            item["frame"],
            item["command"],
            *item["params"],
            int(item["autoContinue"]),
        ]
        lines.append("\t".join(map(str, fields)))
    path = tmp_path / "mission.waypoints"
    path.write_text("\n".join(lines) + "\n")
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(path)) == len(lines) - 1
    return [loader.wp(i) for i in range(loader.count())]


def _enu(lat: float, lon: float, amsl: float) -> tuple[float, float, float]:
    """ENU about the target of a point above mean sea level (N from the EGM96 grid file)."""
    return pymap3d.geodetic2enu(lat, lon, amsl + undulation_m(lat, lon), *TARGET.values())


def test_constants_are_mavlinks():
    assert qgc.MAV_CMD_DO_CHANGE_SPEED == mavlink.MAV_CMD_DO_CHANGE_SPEED
    assert qgc.MAV_CMD_DO_GRIPPER == mavlink.MAV_CMD_DO_GRIPPER
    assert qgc.GRIPPER_ACTION_RELEASE == mavlink.GRIPPER_ACTION_RELEASE
    assert qgc.SPEED_TYPE_GROUNDSPEED == mavlink.SPEED_TYPE_GROUNDSPEED
    assert qgc.MAV_FRAME_GLOBAL_RELATIVE_ALT == mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT
    assert qgc.MAV_FRAME_MISSION == mavlink.MAV_FRAME_MISSION
    for name, value in qgc.VEHICLE_TYPES.items():
        assert getattr(mavlink, f"MAV_TYPE_{name.upper()}") == value
    # The route's query parameter takes exactly these names.
    assert set(typing.get_args(Vehicle)) == set(qgc.VEHICLE_TYPES)


def test_the_file_has_what_qgc_loads():
    """PlanMasterController/MissionController/MissionItem::load's required keys and types."""
    document = json.loads(export(_plan(), "qgc", mission=RELATIVE))
    assert document["fileType"] == "Plan" and document["version"] == 1
    assert isinstance(document["groundStation"], str)
    for key in ("mission", "geoFence", "rallyPoints"):
        assert isinstance(document[key], dict)
    mission = document["mission"]
    assert mission["version"] == 2 and mission["globalPlanAltitudeMode"] == 1
    assert len(mission["plannedHomePosition"]) == 3
    for item in mission["items"]:
        assert item["type"] == "SimpleItem" and isinstance(item["autoContinue"], bool)
        assert len(item["params"]) == 7
        assert all(isinstance(p, int | float) for p in item["params"])
        if item["frame"] == qgc.MAV_FRAME_GLOBAL_RELATIVE_ALT:
            assert item["AltitudeMode"] == 1 and item["Altitude"] == item["params"][6]
    assert [i["doJumpId"] for i in mission["items"]] == [1, 2, 3, 4, 5]


def test_heights_are_above_the_home_below_the_entry(tmp_path):
    plan = _plan()
    document = json.loads(export(plan, "qgc", mission=RELATIVE))
    home, entry, speed, release, gripper, end = _items(document, tmp_path)
    first = plan["trajectory"][0]["position_m"]
    # The home is on the terrain plane straight below the entry: z = 0.2 x east of the target.
    home_enu = _enu(home.x, home.y, home.z)
    expected_home = (first[0], first[1], 0.2 * first[0])
    assert math.dist(home_enu, expected_home) < 0.01
    assert document["firedrop"]["home_enu_m"] == pytest.approx(list(expected_home), abs=1e-3)
    waypoints = [(entry, first), (release, plan["release"]["position_m"])]
    waypoints.append((end, plan["trajectory"][-1]["position_m"]))
    for item, enu in waypoints:
        assert item.frame == mavutil.mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT
        assert item.command == mavutil.mavlink.MAV_CMD_NAV_WAYPOINT
        assert item.z == pytest.approx(enu[2] - expected_home[2], abs=1e-3)
        assert math.dist(_enu(item.x, item.y, home.z + item.z), enu) < 0.01
        assert item.param4 == pytest.approx(60.0)  # Yaw: the heading.
    # The entry is 25 m above the target, the ground below it 0.2 x lower (x < 0: west, downhill).
    assert entry.z == pytest.approx(25.0 - 0.2 * first[0], abs=1e-3) and entry.z > 25.0
    for item in (speed, gripper):
        assert item.frame == mavutil.mavlink.MAV_FRAME_MISSION


def test_the_speed_item_comes_before_the_dive_at_the_release_speed(tmp_path):
    plan = _plan(release_s=1.37)
    items = _items(json.loads(export(plan, "qgc", mission=RELATIVE)), tmp_path)
    commands = [i.command for i in items]
    at = commands.index(mavutil.mavlink.MAV_CMD_DO_CHANGE_SPEED)
    assert commands[at - 1] == commands[at + 1] == mavutil.mavlink.MAV_CMD_NAV_WAYPOINT
    assert at == 2  # After the entry waypoint, before the release waypoint.
    speed = items[at]
    horizontal = math.hypot(*plan["release"]["velocity_mps"][:2])
    assert horizontal == pytest.approx(4.0 + 2.0 * 1.37, abs=1e-6)  # The dive's own speed.
    assert speed.param1 == mavutil.mavlink.SPEED_TYPE_GROUNDSPEED
    assert speed.param2 == pytest.approx(horizontal, abs=0.01)
    assert speed.param3 == -1  # Throttle unchanged.


def test_the_gripper_opens_at_the_release_point(tmp_path):
    plan = _plan(release_s=2.1)
    items = _items(json.loads(export(plan, "qgc", mission=RELATIVE)), tmp_path)
    commands = [i.command for i in items]
    assert commands.count(mavutil.mavlink.MAV_CMD_DO_GRIPPER) == 1
    at = commands.index(mavutil.mavlink.MAV_CMD_DO_GRIPPER)
    gripper, reached = items[at], items[at - 1]
    assert gripper.param2 == mavutil.mavlink.GRIPPER_ACTION_RELEASE
    assert gripper.param1 == 1  # The gripper instance.
    # A DO item runs when the waypoint before it is reached: that waypoint is the release point.
    assert reached.command == mavutil.mavlink.MAV_CMD_NAV_WAYPOINT
    home = items[0]
    where = _enu(reached.x, reached.y, home.z + reached.z)
    assert math.dist(where, plan["release"]["position_m"]) < 0.01
    assert items[at + 1].command == mavutil.mavlink.MAV_CMD_NAV_WAYPOINT  # Then recovery.


@pytest.mark.parametrize("name", sorted(qgc.VEHICLE_TYPES))
def test_vehicle_type_is_settable(name):
    document = json.loads(export(_plan(), "qgc", vehicle=name, mission=RELATIVE))
    assert document["mission"]["vehicleType"] == getattr(mavlink, f"MAV_TYPE_{name.upper()}")


def test_vehicle_default_is_the_papers_hexarotor_and_unknown_names_are_refused():
    document = json.loads(export(_plan(), "qgc", mission=RELATIVE))
    assert document["mission"]["vehicleType"] == mavlink.MAV_TYPE_HEXAROTOR
    with pytest.raises(ExportError) as err:
        export(_plan(), "qgc", vehicle="blimp")
    assert err.value.loc == "vehicle" and err.value.value == "blimp"
    assert "hexarotor" in err.value.message and "quadrotor" in err.value.limit


def test_the_warning_is_in_the_note_and_the_file_name():
    note = json.loads(export(_plan(), "qgc", mission=RELATIVE))["firedrop"]["note"]
    assert "cannot reproduce the dive's timing" in note
    assert "relative to the home" in note and "below the entry point" in note
    assert qgc.file_name("abc", "relative") == "plan-abc-fallback-untimed-relalt.plan"
    assert qgc.file_name("abc", "amsl") == "plan-abc-fallback-untimed-amsl.plan"
