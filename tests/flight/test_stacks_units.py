"""The flight-stack exports as pure functions of a plan: kinematics, events, limits, files."""

from __future__ import annotations

import csv
import io
import json
import math

import numpy as np
import pytest
from flight_stack_plans import dive_plan
from hypothesis import example, given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import common as mavlink

from flight.exports import export, mrs_csv, trajectory_csv
from flight.stacks import ardupilot, px4
from flight.stacks.limits import flight_stack_limits
from flight.stacks.setpoints import setpoints
from schemas import Plan


def test_constants_are_mavlinks():
    assert ardupilot.MAV_FRAME_LOCAL_NED == mavlink.MAV_FRAME_LOCAL_NED
    assert ardupilot.MAV_CMD_DO_GRIPPER == mavlink.MAV_CMD_DO_GRIPPER
    assert ardupilot.GRIPPER_ACTION_RELEASE == mavlink.GRIPPER_ACTION_RELEASE
    # type_mask 0: no POSITION_TARGET_TYPEMASK bit, FORCE_SET (512) clear.
    assert px4.TYPE_MASK_ALL_FIELDS & mavlink.POSITION_TARGET_TYPEMASK_FORCE_SET == 0
    fields = mavlink.MAVLink_set_position_target_local_ned_message.fieldnames
    assert [h for h in ardupilot.HEADER if h not in ("stage", "event")] == [
        f for f in fields if f not in ("target_system", "target_component")
    ]


@settings(max_examples=25, deadline=None)
@given(dt=st.floats(0.01, 0.3), release=st.floats(0.1, 2.9))
@example(dt=0.21875, release=2.875)  # After the last grid sample (2.84 s), before the end (3 s).
def test_setpoints_integrate_to_themselves_and_release_is_exact(dt, release):
    plan = dive_plan(release_s=release)
    sp = setpoints(plan, dt)
    t = sp.t_s
    assert np.all(np.diff(t) > 0)
    # Acceleration integrates to the velocity, velocity to the position (trapezoids).
    v_int = sp.velocity_ned_mps[0] + np.concatenate(
        [
            [np.zeros(3)],
            np.cumsum(
                (sp.acceleration_ned_mps2[1:] + sp.acceleration_ned_mps2[:-1])
                / 2
                * np.diff(t)[:, None],
                axis=0,
            ),
        ]
    )
    assert np.max(np.abs(v_int - sp.velocity_ned_mps)) < 0.05 + 0.5 * dt**2 * 10
    p_int = sp.position_ned_m[0] + np.concatenate(
        [
            [np.zeros(3)],
            np.cumsum(
                (sp.velocity_ned_mps[1:] + sp.velocity_ned_mps[:-1]) / 2 * np.diff(t)[:, None],
                axis=0,
            ),
        ]
    )
    assert np.max(np.abs(p_int - sp.position_ned_m)) < 0.05 + dt**2 * 10
    rows = [i for i, e in enumerate(sp.event) if e == "release"]
    assert len(rows) == 1 and abs(t[rows[0]] - release) < 1e-9
    assert sp.stage[rows[0]] == "release"


def test_ned_is_y_x_minus_z_and_yaw_is_the_bearing():
    plan = dive_plan(heading_deg=60.0)
    rows = list(csv.DictReader(io.StringIO(px4.px4_setpoints_csv(plan, 0.1))))
    first = plan["trajectory"][0]
    assert float(rows[0]["x_m"]) == pytest.approx(first["position_m"][1])
    assert float(rows[0]["y_m"]) == pytest.approx(first["position_m"][0])
    assert float(rows[0]["z_m"]) == pytest.approx(-first["position_m"][2])
    assert float(rows[5]["vz_mps"]) > 0  # Diving: down is positive.
    assert float(rows[0]["yaw_rad"]) == pytest.approx(math.radians(60.0), abs=1e-6)
    assert {r["type_mask"] for r in rows} == {"0"}


def test_end_of_flow_row_and_csv_events_exact():
    plan = dive_plan(release_s=1.37, end_of_flow_s=1.93)
    rows = list(csv.DictReader(io.StringIO(trajectory_csv(plan, 0.1))))
    events = {r["event"]: float(r["t_s"]) for r in rows if r["event"]}
    assert events == {"release": 1.37, "end_of_flow": 1.93}
    guided = list(csv.DictReader(io.StringIO(ardupilot.guided_csv(plan, 0.1))))
    assert [float(r["time_boot_ms"]) for r in guided if r["event"]] == [1370.0, 1930.0]
    # MRS keeps its fixed dt; the sidecar carries the events.
    assert len(mrs_csv(plan, 0.2).splitlines()) == 16
    meta = json.loads(export(plan, "mrs_meta", 0.2, 1000))
    assert meta["dt_s"] == 0.2 and meta["events"][0]["time_s"] == 1.37


def test_limits_of_the_dive():
    limits = flight_stack_limits(dive_plan(descent_mps=10.0))
    assert limits is not None
    px4_rows = {r["name"]: r for r in limits["px4"]["parameters"]}
    assert px4_rows["MPC_TILTMAX_AIR"]["needed"] == pytest.approx(math.degrees(1.43), abs=0.05)
    assert not px4_rows["MPC_TILTMAX_AIR"]["default_suffices"]
    assert px4_rows["MPC_TILTMAX_AIR"]["within_range"]
    assert px4_rows["MPC_Z_VEL_MAX_DN"]["needed"] == pytest.approx(10.0, abs=0.01)
    assert not px4_rows["MPC_Z_VEL_MAX_DN"]["within_range"]  # Its range stops at 4 m/s.
    assert px4_rows["MPC_XY_VEL_MAX"]["default_suffices"]
    assert not limits["px4"]["defaults_suffice"] and not limits["px4"]["settable"]
    ap = {r["name"]: r for r in limits["ardupilot"]["parameters"]}
    assert ap["ANGLE_MAX"]["unit"] == "cdeg" and ap["ANGLE_MAX"]["default"] == 3000
    assert ap["WPNAV_SPEED_DN"]["needed"] == pytest.approx(1000.0, abs=1)
    assert not ap["GRIP_ENABLE"]["default_suffices"]
    gentle = flight_stack_limits(dive_plan(descent_mps=1.0))
    assert gentle is not None
    rows = {r["name"]: r for r in gentle["px4"]["parameters"]}
    assert rows["MPC_Z_VEL_MAX_DN"]["default_suffices"]
    assert flight_stack_limits({"trajectory": []}) is None


def test_params_files():
    plan = dive_plan()
    lines = export(plan, "px4_params", 0.1, 1000).splitlines()
    body = [line.split("\t") for line in lines if not line.startswith("#")]
    assert {b[2] for b in body} == {"MPC_TILTMAX_AIR", "MPC_Z_VEL_MAX_DN", "PD_GRIPPER_EN"}
    # REAL32 (9), but the gripper switch: INT32 (6).
    assert all(len(b) == 5 and b[4] == ("6" if b[2] == "PD_GRIPPER_EN" else "9") for b in body)
    assert any("WARNING MPC_Z_VEL_MAX_DN" in line for line in lines)
    parm = dict(
        line.split(",")
        for line in export(plan, "ardupilot_params", 0.1, 1000).splitlines()
        if not line.startswith("#")
    )
    assert parm["ANGLE_MAX"] == "8000" and parm["GRIP_ENABLE"] == "1"


def test_plan_schema_takes_the_limits():
    limits = flight_stack_limits(dive_plan())
    model = Plan.model_fields["flight_stack_limits"].annotation
    assert model is not None
    from schemas.plan.flight_stacks import FlightStackLimits

    assert FlightStackLimits.model_validate(limits).px4.release == "PX4 v1.15"
