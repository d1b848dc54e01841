"""A worker reads the DEM file handed with its task and gives the planner the DEM by its id.

No pool here: ``run_task`` is what a worker process (and a Ray actor) runs for each
task, called with a real planner. The request has no target, so the planner's answer is
the refusal of a DEM plan without one, which it gives only once it was handed the DEM.
"""

from __future__ import annotations

import pytest
from dem_files import ridge, site_tiff

from planner import Planner
from server.pool import TerrainFile
from server.pool.worker import run_task

REQUEST = {"payload": {"mass_kg": 0.85}, "environment": {"terrain": {"dem_id": "ridge"}}}


@pytest.fixture(scope="module")
def planner() -> Planner:
    return Planner(helper=False)


def _answer(planner: Planner, terrains: dict) -> tuple:
    return run_task(planner, "t1", "plan", {"request": REQUEST}, 2.0, lambda _: None, terrains)


def test_the_handed_dem_reaches_the_planner(planner):
    file = TerrainFile(site_tiff(ridge), "egm96")
    task_id, kind, body, _ = _answer(planner, {"ridge": file})
    assert (task_id, kind, body["loc"]) == ("t1", "scenario", "target")
    assert "a DEM needs the target's WGS84 position" in body["message"]
    _, kind, body, _ = _answer(planner, {})
    assert kind == "scenario" and "was not given" in body["message"]


def test_a_stored_file_that_no_longer_reads_is_refused_by_its_id(planner):
    _, kind, body, _ = _answer(planner, {"ridge": TerrainFile(b"not a tiff", "egm96")})
    assert kind == "scenario" and body["loc"] == "environment.terrain.dem_id"
    assert "ridge no longer reads" in body["message"] and "upload it again" in body["message"]


def test_a_wgs84_start_over_a_dem_plans_in_the_worker(planner):
    """The worker's path: the DEM gives the target's ground (alt_m null, EGM96 300 m) and
    the start, a WGS84 point 40 m south at 325 m AMSL, becomes 40 m out and 25 m up."""
    from dem_files import BASE_M, LAT0, LON0, flat

    south = LAT0 - 40.0 / 111_250.0  # about 40 m (1 degree of latitude is 111.25 km here)
    request = {
        "payload": {"mass_kg": 0.85},
        "environment": {"terrain": {"dem_id": "flat"}},
        "target": {"lat_deg": LAT0, "lon_deg": LON0, "alt_m": None},
        "start": {
            "position": {"lat_deg": south, "lon_deg": LON0, "alt_m": 325.0, "alt_datum": "amsl"}
        },
        "nodes": {"approach": 16, "release": 4, "recovery": 16},
        "risk": {"samples": 0},
        "conventional": {"enabled": False},
    }
    terrains = {"flat": TerrainFile(site_tiff(flat), "egm96")}
    _, kind, plan, _ = run_task(
        planner, "t2", "plan", {"request": request}, 60.0, lambda _: None, terrains
    )
    assert kind == "ok", plan
    assert plan["status"] == "optimal"
    assert plan["request"]["target"]["alt_m"] == pytest.approx(BASE_M, abs=0.01)
    assert plan["request"]["target"]["alt_datum"] == "amsl"
    start = plan["request"]["start"]
    assert start["altitude_m"] == pytest.approx(25.0, abs=0.01)
    assert start["distance_m"] == pytest.approx(40.0, abs=0.2)
    assert plan["heading_deg"] == pytest.approx(0.0, abs=0.01)
    assert plan["start_conversion"]["position"]["alt_m"] == 325.0
    assert plan["site"]["dem_id"] == "flat"
