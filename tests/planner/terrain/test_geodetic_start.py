"""A request with a WGS84 target and start plans and exports with AMSL heights (issue 34).

The start is a WGS84 point with its height above mean sea level; the plan flies from the
ENU start ``enu_request`` derives and says what it was given (``start_conversion``). The
exports' heights are checked against PROJ's EGM96 grid through an explicit pyproj pipeline
and the geodesic of pyproj's ``Geod``, independent of the planner's geoid module and of
pymap3d's conversion the planner uses.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pymap3d
import pytest
from pyproj import Geod, Transformer

import schemas
from flight.exports import export
from flight.finish import finish
from flight.missions.mission import MissionOptions
from planner import Planner, ScenarioError, check_request

TARGET = {"lat_deg": 50.0755, "lon_deg": 14.4378, "alt_m": 250.0, "alt_datum": "amsl"}
START = {"lat_deg": 50.07530, "lon_deg": 14.43730, "alt_m": 275.0, "alt_datum": "amsl"}
AMSL = MissionOptions(heights="amsl")
# H (EGM96) -> h (ellipsoid): PROJ's vgridshift on the grid file itself.
_TO_ELLIPSOID = Transformer.from_pipeline(
    "+proj=pipeline +step +proj=unitconvert +xy_in=deg +xy_out=rad "
    "+step +proj=vgridshift +grids=/usr/share/proj/egm96_15.gtx +multiplier=1 "
    "+step +proj=unitconvert +xy_in=rad +xy_out=deg"
)


def _request(**start) -> dict:
    return {
        "payload": {"mass_kg": 0.85, "release": {"model": "immediate"}},
        "environment": {"wind": {"speed_mps": 3.0, "from_bearing_deg": 135.0}},
        "start": start or {"position": START},
        "target": TARGET,
        "nodes": {"approach": 12, "release": 4, "recovery": 12},
        "risk": {"samples": 0},
        "conventional": {"enabled": False},
    }


def _ellipsoidal(lat: float, lon: float, amsl: float) -> float:
    return float(_TO_ELLIPSOID.transform(lon, lat, amsl)[2])


def _enu(lat: float, lon: float, amsl: float) -> np.ndarray:
    """A point given with its AMSL height in the target's ENU frame, independently."""
    h0 = _ellipsoidal(TARGET["lat_deg"], TARGET["lon_deg"], TARGET["alt_m"])
    e, n, u = pymap3d.geodetic2enu(
        lat, lon, _ellipsoidal(lat, lon, amsl), TARGET["lat_deg"], TARGET["lon_deg"], h0
    )
    return np.array([e, n, u])


def _distance_to_path(path: np.ndarray, point: np.ndarray) -> float:
    """The distance from ``point`` to the polyline through ``path`` (n, 3)."""
    a, b = path[:-1], path[1:]
    ab = b - a
    lengths = np.maximum(np.sum(ab * ab, axis=1), 1e-12)
    share = np.clip(np.sum((point - a) * ab, axis=1) / lengths, 0.0, 1.0)
    return float(np.min(np.linalg.norm(a + share[:, None] * ab - point, axis=1)))


@pytest.fixture(scope="module")
def plan() -> dict:
    result = Planner().plan(_request(), max_wall_s=60.0)
    return finish(result.to_dict())


def test_the_plan_flies_from_the_given_point_and_records_it(plan):
    assert plan["status"] == "optimal"
    schemas.Plan.model_validate(plan)
    conversion = plan["start_conversion"]
    assert conversion["position"] == START
    azimuth, _, distance = Geod(ellps="WGS84").inv(
        TARGET["lon_deg"], TARGET["lat_deg"], START["lon_deg"], START["lat_deg"]
    )
    heading = (azimuth + 180.0) % 360.0  # from the start towards the target
    start = plan["request"]["start"]
    assert start["position"] is None
    assert start["distance_m"] == pytest.approx(distance, abs=0.01)
    assert start["altitude_m"] == pytest.approx(25.0, abs=0.01)  # 275 - 250 AMSL
    assert plan["request"]["constraints"]["heading_deg"] == pytest.approx(heading, abs=0.01)
    assert plan["heading_deg"] == pytest.approx(heading, abs=0.01)
    entry = np.array(plan["entry"]["position_m"])
    np.testing.assert_allclose(entry, _enu(START["lat_deg"], START["lon_deg"], 275.0), atol=0.01)


def test_the_exports_heights_are_amsl(plan):
    """Every waypoint of the QGC .plan and of the .waypoints file is a point of the planned
    trajectory, its height the target's ground (AMSL) plus the plan's height."""
    path = np.array([s["position_m"] for s in plan["trajectory"]])
    document = json.loads(export(plan, "qgc", mission=AMSL))
    items = [i for i in document["mission"]["items"] if i["command"] == 16]
    assert len(items) >= 3
    first = items[0]["params"]
    assert first[4:7] == pytest.approx([START["lat_deg"], START["lon_deg"], 275.0], abs=2e-3)
    for item in items:
        assert item["frame"] == 0  # MAV_FRAME_GLOBAL: AMSL
        lat, lon, alt = item["params"][4:7]
        nearest = _distance_to_path(path, _enu(lat, lon, alt))
        assert nearest < 0.01, (item, nearest)
    lines = export(plan, "ardupilot_waypoints", mission=AMSL).splitlines()[1:]
    rows = [line.split("\t") for line in lines]
    heights = [float(r[10]) for r in rows[1:] if r[3] == "16" and r[2] == "0"]
    assert heights == pytest.approx([i["params"][6] for i in items], abs=1e-3)


def test_a_bearing_from_the_target_puts_the_start_opposite_the_heading():
    request = _request(bearing_from_target_deg=200.0, distance_m=35.0, altitude_m=22.0)
    result = Planner().plan(request, max_wall_s=60.0).to_dict()
    assert result["status"] == "optimal"
    assert result["heading_deg"] == pytest.approx(20.0, abs=1e-6)
    assert result["start_conversion"]["bearing_from_target_deg"] == 200.0
    entry = np.array(result["entry"]["position_m"])
    bearing = np.degrees(np.arctan2(entry[0], entry[1])) % 360.0
    assert bearing == pytest.approx(200.0, abs=1e-6)
    assert np.hypot(entry[0], entry[1]) == pytest.approx(35.0, abs=1e-6)


def test_a_start_too_far_is_refused_naming_the_point():
    far = {**START, "lat_deg": TARGET["lat_deg"] - 0.012}  # about 1.3 km south
    with pytest.raises(ScenarioError) as refused:
        check_request(_request(position=far))
    assert refused.value.loc == "start.position"
    assert "start.distance_m" in refused.value.message


def test_firedrop_plan_takes_a_wgs84_start(tmp_path: Path):
    request = tmp_path / "geodetic.json"
    request.write_text(json.dumps(_request()))
    run = subprocess.run(
        [sys.executable, "-m", "firedrop", "plan", str(request), "--deadline", "60"],
        capture_output=True,
        text=True,
        check=False,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr
    written = json.loads(run.stdout)
    assert written["start_conversion"]["position"] == START
    assert written["request"]["start"]["distance_m"] > 40.0
