"""``firedrop sweep``: a grid of plans on the session's Ray cluster, as a table and a CSV."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys

import pytest
from service_harness import REPO, SMALL_NODES

BASE = {"nodes": dict(SMALL_NODES), "environment": {"wind": {"from_bearing_deg": 135.0}}}


def _sweep(*args: str, timeout_s: float = 600.0) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "firedrop", "sweep", *args],
        cwd=REPO,
        env={**os.environ, "FIREDROP_RAY_ADDRESS": ""},
        capture_output=True,
        text=True,
        timeout=timeout_s,
    )


@pytest.fixture(scope="module")
def base_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("sweep") / "base.json"
    path.write_text(json.dumps(BASE))
    return path


def test_a_grid_planned_on_ray_comes_back_as_a_table_and_a_csv(ray_cluster, base_file, tmp_path):
    out = tmp_path / "sweep.csv"
    done = _sweep(
        str(base_file),
        "--wind",
        "0,3",
        "--slope",
        "0,10",
        "--payload",
        "0.85",
        "--ray-address",
        ray_cluster.address,
        "--workers",
        "2",
        "--deadline",
        "30",
        "--csv",
        str(out),
    )
    assert done.returncode == 0, done.stderr[-3000:]
    lines = done.stdout.strip().splitlines()
    assert lines[0].split() == [
        "wind",
        "m/s",
        "slope",
        "%",
        "payload",
        "kg",
        "status",
        "heading",
        "deg",
        "release",
        "E,N,U",
        "m",
        "miss",
        "m",
        "clearance",
        "m",
        "cost",
        "solve",
        "s",
    ]
    assert len(lines) == 5
    rows = list(csv.DictReader(out.open()))
    # Grid order: wind outermost, then slope, then payload.
    grid = [(float(r["wind_mps"]), float(r["slope_percent"]), float(r["payload_kg"])) for r in rows]
    assert grid == [(0.0, 0.0, 0.85), (0.0, 10.0, 0.85), (3.0, 0.0, 0.85), (3.0, 10.0, 0.85)]
    assert [r["status"] for r in rows] == ["optimal"] * 4
    for row, line in zip(rows, lines[1:], strict=True):
        # Re-flown in the truth model (the motors' lag, the attitude authority): the miss
        # holds the model-form gap too, 0.5-0.7 m on these dives.
        assert float(row["miss_m"]) < 1.0
        assert float(row["clearance_m"]) > 0.0
        # The table prints the CSV's figures.
        assert f"{float(row['heading_deg']):.1f}" in line.split()
    # The slope and the wind change the plan: the grid is not one plan four times.
    assert len({row["release_east_m"] for row in rows}) == 4


def test_a_point_the_service_would_refuse_is_named_before_anything_is_solved(base_file):
    done = _sweep(str(base_file), "--payload", "0.85,600", "--pool", "processes", timeout_s=120)
    assert done.returncode == 2
    assert "payload 600 kg" in done.stderr and "payload.mass_kg" in done.stderr
    assert "Traceback" not in done.stderr


def test_a_list_that_is_not_numbers_is_a_usage_error():
    done = _sweep("--wind", "0,fast", timeout_s=120)
    assert done.returncode == 2
    assert "expected numbers in m/s separated by commas" in done.stderr
    assert "Traceback" not in done.stderr
