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
