"""The export defects of issue 35, each held by a test that failed before its fix.

PX4's TrajectorySetpoint (``msg/TrajectorySetpoint.msg``: ``timestamp`` in
microseconds, ``jerk[3]`` NaN when unused); the CSV release row at the plan's
own release state and mass; MRS and CSV keep the plan's tail; ArduPilot's
mission starts with a takeoff (Copter's AUTO from the ground needs one); PX4's
limits name the gripper and the thrust floor; PSC_JERK_Z's documented range
(``AC_PosControl.cpp``: 5-50 m/s^3) is checked; ``ardupilot_waypoints`` is listed
where the formats are.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np
import pytest
from flight_stack_plans import dive_plan
from pymavlink import mavutil, mavwp

from flight.exports import export, mrs_csv, trajectory_csv
from flight.stacks.limits import flight_stack_limits
from flight.stacks.params_files import ardupilot_parm

ROOT = Path(__file__).parents[2]
TARGET = {"lat_deg": 47.0, "lon_deg": 8.0, "alt_m": 400.0, "alt_datum": "amsl"}


def _exact_release_plan(duration_s: float = 3.0, release_s: float = 1.371) -> dict:
    """The synthetic dive, its release between two samples with its own exact state."""
    plan = dive_plan(duration_s=duration_s, release_s=release_s)
    plan["request"] = {"target": TARGET, "vehicle": {"mass_kg": 3.02, "max_thrust_n": 51.0}}
    return plan


def _rows(text: str) -> list[dict]:
    return list(csv.DictReader(io.StringIO(text)))


def test_px4_setpoints_have_microsecond_timestamps_and_nan_jerk():
    plan = _exact_release_plan()
    rows = _rows(export(plan, "px4_setpoints", dt=0.05))
    assert "t_s" not in rows[0]
    assert [int(r["timestamp_us"]) for r in rows[:3]] == [0, 50_000, 100_000]
    release = next(r for r in rows if r["event"] == "release")
    assert int(release["timestamp_us"]) == 1_371_000
    for axis in "xyz":
        assert all(math.isnan(float(r[f"jerk_{axis}_mps3"])) for r in rows)


def test_the_csv_release_row_is_the_plans_release_state_and_mass():
    plan = _exact_release_plan()
    release = next(r for r in _rows(trajectory_csv(plan, dt=0.02)) if r["event"] == "release")
    assert [float(release[k]) for k in ("x_m", "y_m", "z_m")] == pytest.approx(
        plan["release"]["position_m"], abs=1e-6
    )
    assert [float(release[k]) for k in ("vx_mps", "vy_mps", "vz_mps")] == pytest.approx(
        plan["release"]["velocity_mps"], abs=1e-6
    )
    assert float(release["mass_kg"]) == 3.87  # aboard as it goes, not 3.02 nor between


def test_mrs_and_csv_keep_the_plans_last_samples():
    plan = _exact_release_plan()
    last = plan["trajectory"][-1]  # at 3.0 s: the 0.35 s grid's last sample is 2.8 s
    rows = _rows(trajectory_csv(plan, dt=0.35))
    assert float(rows[-1]["t_s"]) == pytest.approx(last["t_s"])
    assert [float(rows[-1][k]) for k in ("x_m", "y_m", "z_m")] == pytest.approx(
        last["position_m"], abs=1e-6
    )
    lines = mrs_csv(plan, dt=0.35).strip().splitlines()
    assert len(lines) == math.ceil(last["t_s"] / 0.35) + 1  # a last line past the end
    final = np.array([float(v) for v in lines[-1].split(",")[:3]])
    beyond = (len(lines) - 1) * 0.35 - last["t_s"]
    expected = np.array(last["position_m"]) + beyond * np.array(last["velocity_mps"])
    assert final == pytest.approx(expected, abs=1e-5)


def test_the_ardupilot_mission_starts_with_a_takeoff(tmp_path):
    path = tmp_path / "mission.waypoints"
    path.write_text(export(_exact_release_plan(), "ardupilot_waypoints"))
    loader = mavwp.MAVWPLoader()
    loader.load(str(path))
    assert loader.wp(1).command == mavutil.mavlink.MAV_CMD_NAV_TAKEOFF


def test_px4_limits_name_the_gripper_and_the_thrust_floor():
    plan = _exact_release_plan()
    rows = {r["name"]: r for r in flight_stack_limits(plan)["px4"]["parameters"]}
    gripper = rows["PD_GRIPPER_EN"]
    assert gripper["needed"] == 1 and gripper["default"] == 0 and not gripper["default_suffices"]
    floor = rows["MPC_THR_MIN"]
    assert floor["floor"] and floor["default"] == 0.12
    assert floor["needed"] == pytest.approx(38.0 / 51.0, abs=1e-3)  # the least thrust, of full
    assert floor["default_suffices"] and floor["within_range"]


def test_psc_jerk_z_out_of_its_range_is_warned():
    plan = _exact_release_plan()
    rows = {r["name"]: r for r in flight_stack_limits(plan)["ardupilot"]["parameters"]}
    jerk = rows["PSC_JERK_Z"]
    assert (jerk["range_min"], jerk["range_max"]) == (5.0, 50.0)
    plan["trajectory"][40]["velocity_mps"][2] += 3.0  # a kink: jerk far above 50 m/s^3
    rows = {r["name"]: r for r in flight_stack_limits(plan)["ardupilot"]["parameters"]}
    assert rows["PSC_JERK_Z"]["needed"] > 50.0 and not rows["PSC_JERK_Z"]["within_range"]
    assert "# WARNING PSC_JERK_Z" in ardupilot_parm(plan)


def test_ardupilot_waypoints_is_listed_in_export_help_and_the_service_doc(capsys):
    from firedrop.cli import main

    with pytest.raises(SystemExit):
        main(["export", "--help"])
    assert "ardupilot_waypoints" in capsys.readouterr().out
    docs = (ROOT / "docs" / "service.md").read_text()
    route = next(line for line in docs.splitlines() if "/trajectory?format=" in line)
    assert "ardupilot_waypoints" in route
