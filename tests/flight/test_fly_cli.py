"""``firedrop fly`` as a crew runs it: exit codes, words for bad input, the operator's abort,
and the re-plans at work."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading

import pytest
from flying import SimVehicle

from firedrop.cli import main
from flight.executor.executor import Executor
from flight.executor.operator import OperatorAbort
from flight.executor.replanning import ReplanWorker
from flight.mavlink.options import FlyOptions


def _file(tmp_path, plan) -> str:
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(plan))
    return str(path)


def test_fly_flies_exits_zero_and_writes_its_report(paper_plan, tmp_path):
    plan = _file(tmp_path, paper_plan)
    with SimVehicle(paper_plan, "ardupilot", tmp_path) as vehicle:
        command = [sys.executable, "-m", "firedrop", "fly", plan, "--connect", vehicle.url]
        command += ["--stack", "ardupilot", "--report", str(tmp_path / "r.json"), "--hold-s", "0.5"]
        command += ["--replan-hz", "0"]  # the re-planning worker: test_replans_... below
        done = subprocess.run(command, capture_output=True, text=True, timeout=180)
        vehicle.stop()
    assert done.returncode == 0, done.stderr
    assert "firedrop fly: flown on ardupilot, in GUIDED, handed back LOITER" in done.stderr
    report = json.loads((tmp_path / "r.json").read_text())
    assert report["format"] == "firedrop-flight-report/1" and report["heartbeat_hz"] >= 1.0
    assert vehicle.landing_miss_m(report["target_ned_m"]) < 1.0


@pytest.mark.parametrize(
    "change, words",
    [
        ({"status": "infeasible", "reason": "no plan"}, "not optimal (no plan)"),
        ({"request": {"payload": {"mass_kg": 0.85}}}, "has no request.target"),
    ],
)
def test_a_plan_that_cannot_be_flown_is_refused_in_words(
    paper_plan, tmp_path, capsys, change, words
):  # noqa: E501
    plan = _file(tmp_path, {**paper_plan, **change})
    assert main(["fly", plan, "--connect", "udpout:127.0.0.1:9", "--stack", "px4"]) == 2
    assert words in capsys.readouterr().err


def test_a_bad_url_or_no_vehicle_is_refused_in_words(paper_plan, tmp_path, capsys):
    plan = _file(tmp_path, paper_plan)
    assert main(["fly", plan, "--connect", "udp:nowhere", "--stack", "px4"]) == 2
    assert "is not a MAVLink connection URL" in capsys.readouterr().err
    args = ["fly", plan, "--connect", "udpout:127.0.0.1:9", "--stack", "px4"]
    assert main([*args, "--replan-hz", "0", "--connect-timeout-s", "1"]) == 2
    assert "no HEARTBEAT from an autopilot" in capsys.readouterr().err
    assert main([*args, "--replan-hz", "0", "--component-id", "0"]) == 2
    assert "MAV_COMP_ID_ALL" in capsys.readouterr().err


def test_sigterm_is_the_operators_abort(paper_plan, tmp_path):
    operator = OperatorAbort()
    operator.install(keys=False)
    timer = threading.Timer(3.5, os.kill, (os.getpid(), signal.SIGTERM))
    try:
        with SimVehicle(paper_plan, "px4", tmp_path) as vehicle:
            timer.start()
            options = FlyOptions(stack="px4", hold_s=0.5, replan_hz=0.0)
            report = Executor(paper_plan, vehicle.url, options, operator=operator).run()
            vehicle.stop()
    finally:
        timer.cancel()
        operator.uninstall()
    assert report.outcome == "aborted" and report.reasons == ["operator abort (SIGTERM)"]
    assert report.mode_handed_back == "AUTO_LOITER" and vehicle.log["payload"]["opened_at"] is None


def test_replans_from_the_measured_state_are_flown(paper_plan, tmp_path):
    worker = ReplanWorker(rate_hz=5.0)
    try:
        with SimVehicle(paper_plan, "px4", tmp_path) as vehicle:
            options = FlyOptions(stack="px4", hold_s=0.5, replan_error_m=0.0)
            report = Executor(paper_plan, vehicle.url, options, replanner=worker).run()
            vehicle.stop()
    finally:
        worker.close()
    statuses = [r["status"] for r in report.replans]
    assert len(statuses) >= 2 and "optimal" in statuses
    assert report.adopted and all(
        a[1] <= a[0] for a in report.adopted
    )  # flown after it was measured
    assert all(r["solve_ms"] > 0 for r in report.replans)
    assert report.mode_handed_back == "AUTO_LOITER"  # flown or aborted, it ends in a hold
