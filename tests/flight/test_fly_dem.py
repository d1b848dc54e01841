"""``firedrop fly`` of a plan over a DEM: its re-plans fly over the same DEM, given with
``--dem`` (checked to be the plan's), and without one the flight is refused before anything
moves."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from dem_files import LAT0, LON0, flat, ridge, site_tiff
from flying import SimVehicle

from firedrop.cli import main
from flight.finish import finish
from planner import read_dem

RIDGE_REQUEST = {
    "payload": {"mass_kg": 0.85},
    "target": {"lat_deg": LAT0, "lon_deg": LON0},
    "constraints": {"heading_deg": 0.0},
    "risk": {"samples": 0},
    "conventional": {"enabled": False},
    "environment": {"terrain": {"dem_id": "ridge"}},
}


@pytest.fixture(scope="module")
def ridge_files(tmp_path_factory, planner):
    """The ridge's GeoTIFF, a flat DEM's, and the plan over the ridge, as files."""
    where = tmp_path_factory.mktemp("fly-dem")
    ridge_tif, flat_tif = where / "ridge.tif", where / "flat.tif"
    ridge_tif.write_bytes(site_tiff(ridge, half_m=250.0, step_m=2.5))
    flat_tif.write_bytes(site_tiff(flat, half_m=250.0, step_m=2.5))
    dem = read_dem(ridge_tif, vertical_datum="egm96")
    result = planner.plan(RIDGE_REQUEST, max_wall_s=60.0, dems={"ridge": dem})
    assert result.status == "optimal", result.reason
    plan = finish(result.to_dict())
    plan_file = where / "ridge-plan.json"
    plan_file.write_text(json.dumps(plan))
    return plan, plan_file, ridge_tif, flat_tif


def test_a_dem_plan_without_its_dem_or_with_another_is_refused_in_words(ridge_files, capsys):
    _, plan_file, _, flat_tif = ridge_files
    args = ["fly", str(plan_file), "--connect", "udpout:127.0.0.1:9", "--stack", "px4"]
    assert main(args) == 2
    assert "give its GeoTIFF with --dem FILE" in capsys.readouterr().err
    assert main([*args, "--dem", str(flat_tif)]) == 2
    assert "is not the plan's DEM" in capsys.readouterr().err


def test_a_dem_plan_re_plans_over_its_dem_in_flight(ridge_files, tmp_path):
    plan, plan_file, ridge_tif, _ = ridge_files
    report_file = tmp_path / "report.json"
    with SimVehicle(plan, "px4", tmp_path) as vehicle:
        command = [sys.executable, "-m", "firedrop", "fly", str(plan_file), "--stack", "px4"]
        command += ["--connect", vehicle.url, "--dem", str(ridge_tif), "--hold-s", "0.5"]
        command += ["--replan-error-m", "0", "--report", str(report_file), "--no-post"]
        done = subprocess.run(command, capture_output=True, text=True, timeout=240)
        vehicle.stop()
    # Re-planning at every chance (--replan-error-m 0) on a loaded machine can end in the
    # tracking-error abort, plane or DEM alike (test_fly_cli.py's re-plan test allows it too):
    # what is checked here is that the re-plans are solved over the DEM, not refused.
    assert done.returncode in (0, 1), done.stderr
    report = json.loads(report_file.read_text())
    statuses = [r["status"] for r in report["replans"]]
    assert statuses.count("optimal") >= 2, report["replans"]
    assert report["mode_handed_back"] == "AUTO_LOITER"
