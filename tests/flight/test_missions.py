"""Mission files and their heights: the geoid, the request's datum, takeoff/land, .waypoints.

Heights are checked against the EGM96 grid file read without PROJ
(``egm96_grid``); missions are read back by pymavlink's MAVWPLoader.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pymap3d
import pytest
from egm96_grid import undulation_m
from flight_stack_plans import dive_plan
from pymavlink import mavutil, mavwp

from flight.exports import export
from flight.missions.mission import MissionOptions
from flight.samples import ExportError, geodetic_points
from planner.terrain import geoid
from schemas import GeodeticPoint

TARGET = {"lat_deg": 5.0, "lon_deg": 78.0, "alt_m": 30.0}  # South of India: N = -104.7 m.
MAV = mavutil.mavlink


def _plan(target: dict | None = None) -> dict:
    """The synthetic dive with its release state taken from its own trajectory."""
    plan = dive_plan()
    t = np.array([s["t_s"] for s in plan["trajectory"]])
    for key in ("position_m", "velocity_mps"):
        values = np.array([s[key] for s in plan["trajectory"]])
        at = plan["release"]["time_s"]
        plan["release"][key] = [float(np.interp(at, t, values[:, i])) for i in range(3)]
    plan["request"] = {"target": target or TARGET}
    return plan


def _load(text: str, tmp_path) -> list:
    path = tmp_path / "mission.waypoints"
    path.write_text(text)
    loader = mavwp.MAVWPLoader()
    loader.load(str(path))
    return [loader.wp(i) for i in range(loader.count())]


@pytest.mark.parametrize("lat,lon", [(0.0, 0.0), (50.0, 10.0), (5.0, 78.0), (-33.86, 151.2)])
def test_undulation_is_the_grid_files(lat, lon):
    assert geoid.available()
    assert geoid.undulation_m(lat, lon)[0] == pytest.approx(undulation_m(lat, lon), abs=1e-4)
    assert abs(geoid.undulation_m(lat, lon)[0]) > 10  # Not PROJ's ballpark N = 0.


def test_without_the_grid_there_is_no_amsl(monkeypatch):
    monkeypatch.setattr(geoid._local, "transformers", {geoid.EGM96: None}, raising=False)
    assert not geoid.available()
    with pytest.raises(geoid.GeoidUnavailable, match="proj-data"):
        geoid.undulation_m(0.0, 0.0)
    points = geodetic_points(_plan(), [[0.0, 0.0, 0.0]])
    assert points is not None and points.alt_amsl_m is None
    assert points.columns == ["lat_deg", "lon_deg", "alt_ellipsoid_m"]
    # A mission falls back to relative heights, and refuses AMSL by name.
    assert json.loads(export(_plan(), "qgc"))["firedrop"]["heights"] == "relative"
    with pytest.raises(ExportError) as err:
        export(_plan(), "qgc", mission=MissionOptions(heights="amsl"))
    assert err.value.loc == "heights" and "proj-data" in err.value.message


def test_an_amsl_target_is_raised_by_the_undulation():
    amsl = {**TARGET, "alt_datum": "amsl"}
    GeodeticPoint.model_validate(amsl)  # The schema takes it.
    points = geodetic_points(_plan(amsl), [[0.0, 0.0, 0.0], [0.0, 0.0, 20.0]])
    assert points is not None and points.alt_ellipsoid_m is not None
    assert points.alt_amsl_m == pytest.approx([30.0, 50.0], abs=1e-3)
    n = undulation_m(5.0, 78.0)
    assert points.alt_ellipsoid_m == pytest.approx([30.0 + n, 50.0 + n], abs=1e-3)


def test_an_amsl_target_without_the_grid_stays_amsl(monkeypatch):
    monkeypatch.setattr(geoid._local, "transformers", {geoid.EGM96: None}, raising=False)
    plan = _plan({**TARGET, "alt_datum": "amsl"})
    points = geodetic_points(plan, [[0.0, 0.0, 5.0]])
    assert points is not None and points.alt_ellipsoid_m is None
    assert points.alt_amsl_m == pytest.approx([35.0], abs=1e-6)
    document = json.loads(export(plan, "qgc"))
    assert document["firedrop"]["heights"] == "amsl"
    assert document["mission"]["plannedHomePosition"][2] == pytest.approx(30.0, abs=1e-3)


def test_an_unknown_datum_is_named():
    with pytest.raises(ExportError) as err:
        export(_plan({**TARGET, "alt_datum": "msl"}), "csv")
    assert err.value.loc == "request.target.alt_datum"


def test_qgc_takeoff_and_land(tmp_path):
    plan = _plan()
    plain = json.loads(export(plan, "qgc"))["mission"]["items"]
    document = json.loads(export(plan, "qgc", mission=MissionOptions(takeoff=True, land=True)))
    items = document["mission"]["items"]
    assert [i["command"] for i in items] == [
        MAV.MAV_CMD_NAV_TAKEOFF,
        *(i["command"] for i in plain),
        MAV.MAV_CMD_NAV_LAND,
    ]
    assert [i["doJumpId"] for i in items] == list(range(1, len(items) + 1))
    takeoff, entry, land = items[0], items[1], items[-1]
    home = document["mission"]["plannedHomePosition"]
    # Take off at the home up to the entry's height; land back at the home, on its ground.
    assert takeoff["params"][4:6] == home[:2] and land["params"][4:6] == home[:2]
    assert takeoff["params"][6] == entry["params"][6] and land["params"][6] == home[2]
    assert takeoff["frame"] == land["frame"] == MAV.MAV_FRAME_GLOBAL
    only_land = json.loads(export(plan, "qgc", mission=MissionOptions(land=True)))
    assert only_land["mission"]["items"][0]["command"] == MAV.MAV_CMD_NAV_WAYPOINT


def test_ardupilot_waypoints_read_back(tmp_path):
    plan = _plan()
    text = export(plan, "ardupilot_waypoints")
    assert text.startswith("QGC WPL 110\n")
    items = _load(text, tmp_path)
    commands = [w.command for w in items]
    assert commands == [
        MAV.MAV_CMD_NAV_WAYPOINT,  # Home.
        MAV.MAV_CMD_NAV_TAKEOFF,  # Always: Copter's AUTO needs it from the ground.
        MAV.MAV_CMD_NAV_WAYPOINT,
        MAV.MAV_CMD_DO_CHANGE_SPEED,
        MAV.MAV_CMD_NAV_WAYPOINT,
        MAV.MAV_CMD_DO_GRIPPER,
        MAV.MAV_CMD_NAV_WAYPOINT,
    ]
    assert items[0].current == 1 and [w.seq for w in items] == list(range(7))
    gripper, speed = items[5], items[3]
    assert gripper.param2 == MAV.GRIPPER_ACTION_RELEASE == 0
    horizontal = math.hypot(*plan["release"]["velocity_mps"][:2])
    assert speed.param1 == MAV.SPEED_TYPE_GROUNDSPEED
    assert horizontal > 2.0 and speed.param2 == pytest.approx(horizontal, abs=0.01)
    # AMSL heights (frame 0): back to ENU with the grid file's N.
    for item, enu in (
        (items[4], plan["release"]["position_m"]),
        (items[6], plan["trajectory"][-1]["position_m"]),
    ):
        assert item.frame == MAV.MAV_FRAME_GLOBAL
        h = item.z + undulation_m(item.x, item.y)
        assert math.dist(pymap3d.geodetic2enu(item.x, item.y, h, 5.0, 78.0, 30.0), enu) < 0.01
    # The QGC plan with its takeoff holds the same items.
    takeoff = MissionOptions(takeoff=True)
    qgc_items = json.loads(export(plan, "qgc", mission=takeoff))["mission"]["items"]
    assert [i["command"] for i in qgc_items] == commands[1:]
    for item, w in zip(qgc_items, items[1:], strict=True):
        read = [w.param1, w.param2, w.param3, w.param4, w.x, w.y, w.z]
        assert item["params"] == pytest.approx(read, abs=1e-6) and item["frame"] == w.frame


def test_ardupilot_waypoints_relative_with_takeoff_and_land(tmp_path):
    options = MissionOptions(heights="relative", takeoff=True, land=True)
    items = _load(export(_plan(), "ardupilot_waypoints", mission=options), tmp_path)
    assert items[1].command == MAV.MAV_CMD_NAV_TAKEOFF
    assert items[-1].command == MAV.MAV_CMD_NAV_LAND and items[-1].z == 0.0
    assert {w.frame for w in items[1:] if w.command in (16, 21, 22)} == {3}
    assert items[1].z == pytest.approx(25.0, abs=1e-3)  # Flat ground: the entry is 25 m up.
