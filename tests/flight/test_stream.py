"""``firedrop stream``: the executor's open loop, with its housekeeping, against the simulator."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from flight_stack_plans import dive_plan
from flying import SimVehicle

from flight.mavlink.options import MAV_COMP_ID_ONBOARD_COMPUTER


def test_stream_flies_open_loop_with_the_executors_housekeeping(paper_plan, tmp_path):
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(paper_plan))
    with SimVehicle(paper_plan, "px4", tmp_path) as vehicle:
        to = f"udp:127.0.0.1:{vehicle.port}"
        command = [sys.executable, "-m", "firedrop", "stream", str(path), "--to", to]
        command += ["--stack", "px4", "--report", str(tmp_path / "report.json")]
        done = subprocess.run(command, capture_output=True, text=True, timeout=120)
        vehicle.stop()
    assert done.returncode == 0, done.stderr
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["outcome"] == "flown" and not report["closed_loop"] and not report["replans"]
    assert report["release"]["trigger"] == "plan clock (open loop)"
    beats = [r for r in vehicle.heartbeat_rows() if r[2] == MAV_COMP_ID_ONBOARD_COMPUTER]
    assert all(r[5] for r in beats) and np.max(np.diff([r[0] for r in beats])) < 1.0
    entered = vehicle.log["flight_mode_entered"]
    assert vehicle.setpoints()[0, 0] < entered - 0.5  # pre-streamed before OFFBOARD
    assert [m["mode"] for m in vehicle.events("mode")] == ["OFFBOARD", "AUTO_LOITER"]
    # Open loop, the release on the plan's clock: still near the target, the latency led.
    assert vehicle.landing_miss_m(report["target_ned_m"]) < 2.0


def test_stream_dry_run_leads_the_gripper_by_its_latency(paper_plan, tmp_path, capsys):
    from firedrop.cli import main

    path = tmp_path / "plan.json"
    path.write_text(json.dumps(paper_plan))
    assert main(["stream", str(path), "--to", "udp:127.0.0.1:9", "--dry-run"]) == 0
    lines = capsys.readouterr().out.splitlines()
    gripper = [line for line in lines if "COMMAND_LONG" in line]
    assert len(gripper) == 1
    latency = paper_plan["request"]["uncertainty"]["gripper_latency_s"]
    at = float(gripper[0].split()[0])
    assert at == pytest.approx(paper_plan["release"]["time_s"] - latency, abs=1e-3)


def test_stream_without_pymavlink_says_how_to_install_it(tmp_path, monkeypatch, capsys):
    from firedrop.cli import main

    path = tmp_path / "plan.json"
    path.write_text(json.dumps(dive_plan(duration_s=0.5, release_s=0.2)))
    monkeypatch.setitem(sys.modules, "pymavlink", None)  # find_spec: not installed.
    assert main(["stream", str(path), "--to", "udp:127.0.0.1:9"]) == 2
    assert "pip install 'pymavlink" in capsys.readouterr().err
    # A dry run needs no MAVLink library: it only prints the schedule.
    assert main(["stream", str(path), "--to", "udp:127.0.0.1:9", "--dry-run"]) == 0


def test_pymavlink_is_a_runtime_dependency():
    """``firedrop stream`` ships with firedrop: pymavlink is not only a test extra."""
    import tomllib
    from pathlib import Path

    project = tomllib.loads((Path(__file__).parents[2] / "pyproject.toml").read_text())["project"]
    assert any(dep.startswith("pymavlink") for dep in project["dependencies"])
