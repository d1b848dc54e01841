"""The executor flies the paper's drop against the simulated vehicle, for PX4 and ArduPilot.

Real sockets on loopback, real pymavlink, the vehicle in its own process with its
EKF origin about 100 m from the target (``for_plan``'s default: 70 m south and
west of it, 3 m below). What is asserted comes from the simulator's log (its
own clock and ground truth) wherever it can, else from the executor's report.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from flying import SimVehicle

from flight.executor.executor import Executor
from flight.mavlink.options import MAV_COMP_ID_ONBOARD_COMPUTER, FlyOptions
from flight.mavlink.reference import ACCELERATION_ONLY, PVA
from flight.simulator.config import Faults

MAV_CMD_DO_SET_MODE = 176
MAV_CMD_DO_GRIPPER = 211


def fly(plan, vehicle, tmp_path, **options):
    settings = {"hold_s": 0.5, "prestream_s": 0.6, "tlog": tmp_path / "flight.tlog"}
    settings.update(options)
    report = Executor(plan, vehicle.url, FlyOptions(stack=vehicle.config.stack, **settings)).run()
    report.write(tmp_path / "report.json")
    vehicle.stop()
    return report


STACKS = [("px4", "OFFBOARD", "AUTO_LOITER"), ("ardupilot", "GUIDED", "LOITER")]


@pytest.mark.parametrize("stack, mode, found", STACKS)
def test_the_paper_drop_lands_within_a_metre_of_the_target(
    paper_plan, tmp_path, stack, mode, found
):
    with SimVehicle(paper_plan, stack, tmp_path) as vehicle:
        report = fly(paper_plan, vehicle, tmp_path)
    assert report.outcome == "flown", report.reasons
    origin_to_target = np.linalg.norm(np.array(report.target_ned_m[:2]))
    assert origin_to_target > 95.0  # the EKF origin is about 100 m from the target
    assert vehicle.landing_miss_m(report.target_ned_m) < 1.0
    # The vehicle saw MAVLink 2 heartbeats at 1 Hz or more from a valid component.
    beats = [row for row in vehicle.heartbeat_rows() if row[2] == MAV_COMP_ID_ONBOARD_COMPUTER]
    assert beats and all(row[5] for row in beats)  # MAVLink 2 framing
    times = np.array([row[0] for row in beats])
    assert np.max(np.diff(times)) < 1.0 and len(beats) >= 2
    # The mode came after pre-streamed setpoints and its ACK; it was handed back after.
    entered = vehicle.log["flight_mode_entered"]
    before = vehicle.setpoints()[vehicle.setpoints()[:, 0] < entered]
    assert len(before) >= 10 and before[-1, 0] - before[0, 0] >= 0.5
    assert report.mode_command["answers"][0][1] == "ACCEPTED"
    modes = [e["mode"] for e in vehicle.events("mode")]
    assert modes == [mode, found]
    assert report.mode_found == report.mode_handed_back == found
    # The release: led by the gripper's latency, answered, the payload gone.
    latency = paper_plan["request"]["uncertainty"]["gripper_latency_s"]
    assert report.release.latency_led_s >= latency
    assert report.release.confirmed and report.release.payload == "released"
    assert vehicle.log["payload"]["left_at"] == pytest.approx(
        vehicle.log["payload"]["opened_at"] + latency, abs=0.01
    )
    kinds = tlog_kinds(tmp_path / "flight.tlog")  # both directions, as pymavlink reads it
    assert ("SET_POSITION_TARGET_LOCAL_NED", MAV_COMP_ID_ONBOARD_COMPUTER) in kinds
    assert ("LOCAL_POSITION_NED", 1) in kinds and ("COMMAND_ACK", 1) in kinds
    saved = json.loads((tmp_path / "report.json").read_text())
    assert saved["outcome"] == "flown" and saved["release"]["predicted_miss_m"] < 1.0
    assert saved["track"] and saved["tracking_error_max_m"] < 8.0


def tlog_kinds(path):
    """(message, source component) pairs of a tlog, read back by pymavlink."""
    from flight.mavlink.connection import mavutil

    log = mavutil().mavlink_connection(str(path))
    kinds = set()
    while (msg := log.recv_match()) is not None:
        kinds.add((msg.get_type(), msg.get_srcComponent()))
    return kinds


def test_a_stuck_gripper_flies_the_failsafe_branch(stuck_plan, tmp_path):
    faults = Faults(stuck_gripper=True)
    with SimVehicle(stuck_plan, "px4", tmp_path, faults=faults) as vehicle:
        report = fly(stuck_plan, vehicle, tmp_path)
    assert report.outcome == "flown", report.reasons
    assert vehicle.log["payload"]["opened_at"] is not None
    assert vehicle.log["payload"]["left_at"] is None  # the payload stayed aboard
    assert report.release.payload == "stuck"
    assert "failsafe branch" in (report.failsafe or "")
    # The branch's own setpoints were flown after the release: the nominal recovery climbs
    # away light, the branch levels off loaded; the vehicle kept above the ground.
    assert vehicle.min_height_m() > 1.0
    assert np.median(report.release.mass_estimates_kg) > 3.5


def test_link_loss_aborts_to_a_brake_then_a_hold_within_half_a_second(paper_plan, tmp_path):
    faults = Faults(downlink_loss_s=2.0)
    with SimVehicle(paper_plan, "px4", tmp_path, faults=faults) as vehicle:
        report = fly(paper_plan, vehicle, tmp_path)
    assert report.outcome == "aborted" and "link lost" in report.reasons[0]
    onset = vehicle.events("fault")[0]["onset"]
    brake = vehicle.first_brake_after(onset)
    assert brake is not None and brake - onset <= 0.5
    after = vehicle.setpoints()[vehicle.setpoints()[:, 0] > brake]
    holds = after[(after[:, 1] == PVA) & np.all(after[:, 5:8] == 0.0, axis=1)]
    assert len(holds) > 5  # then a hold: a position with no velocity
    # The mode was asked back although no ACK came (the downlink is gone).
    set_modes = [c for c in vehicle.log["commands"] if c[1] == MAV_CMD_DO_SET_MODE]
    assert len(set_modes) >= 2 and set_modes[-1][0] > brake


def test_a_refused_mode_aborts_before_any_aggressive_setpoint(paper_plan, tmp_path):
    faults = Faults(refuse_mode=True)
    with SimVehicle(paper_plan, "ardupilot", tmp_path, faults=faults) as vehicle:
        report = fly(paper_plan, vehicle, tmp_path)
    assert report.outcome == "aborted"
    assert "DO_SET_MODE GUIDED answered FAILED" in report.reasons[0]
    assert not vehicle.events("mode")
    start = np.array(vehicle.config.start_ned_m)
    sent = vehicle.setpoints()
    # Within GPS_GLOBAL_ORIGIN's encoding (1e-7 deg, about a centimetre).
    assert len(sent) and np.allclose(sent[:, 2:5], start, atol=0.02)
    assert np.all(sent[:, 5:11] == 0.0)  # the start's hold only: no velocity, no acceleration


def test_an_unanswered_release_is_sent_again(paper_plan, tmp_path):
    faults = Faults(drop_gripper_acks=1)
    with SimVehicle(paper_plan, "ardupilot", tmp_path, faults=faults) as vehicle:
        report = fly(paper_plan, vehicle, tmp_path)
    assert report.outcome == "flown", report.reasons
    grippers = [c for c in vehicle.log["commands"] if c[1] == MAV_CMD_DO_GRIPPER]
    assert [c[3] for c in grippers][:2] == [0, 1]  # confirmation counts the resend
    assert report.release.confirmed
    assert vehicle.landing_miss_m(report.target_ned_m) < 1.0


def test_an_estimator_fault_aborts(paper_plan, tmp_path):
    faults = Faults(estimator_fault_s=2.0)
    with SimVehicle(paper_plan, "ardupilot", tmp_path, faults=faults) as vehicle:
        report = fly(paper_plan, vehicle, tmp_path)
    assert report.outcome == "aborted" and "estimator fault" in report.reasons[0]
    assert report.mode_handed_back == "LOITER"


def test_a_stock_vehicle_is_refused_with_the_parameters_to_set(paper_plan, tmp_path):
    with SimVehicle(paper_plan, "px4", tmp_path, ready=False) as vehicle:
        report = fly(paper_plan, vehicle, tmp_path)
    assert report.outcome == "refused"
    words = " ".join(report.reasons)
    assert "MPC_Z_VEL_MAX_DN is 1.5" in words and "PD_GRIPPER_EN is 0" in words
    assert vehicle.log["setpoints"] == []  # nothing was sent before the refusal


def test_a_stuck_payload_without_a_failsafe_branch_levels_at_full_thrust(paper_plan, tmp_path):
    faults = Faults(stuck_gripper=True)
    with SimVehicle(paper_plan, "ardupilot", tmp_path, faults=faults) as vehicle:
        report = fly(paper_plan, vehicle, tmp_path)
    assert report.release.payload == "stuck"
    assert "no failsafe branch; level at full thrust" in (report.failsafe or "")
    opened = vehicle.log["payload"]["opened_at"]
    after = vehicle.setpoints()[vehicle.setpoints()[:, 0] > opened]
    level = after[after[:, 1] == ACCELERATION_ONLY]
    assert len(level) > 3 and np.all(level[:, 8:10] == 0.0) and np.all(level[:, 10] < 0.0)


def test_a_tracking_error_beyond_its_bound_aborts(paper_plan, tmp_path):
    with SimVehicle(paper_plan, "px4", tmp_path) as vehicle:
        report = fly(paper_plan, vehicle, tmp_path, max_tracking_error_m=0.3)
    assert report.outcome == "aborted"
    assert report.reasons[0].startswith("tracking error") and "beyond 0.3 m" in report.reasons[0]
    assert report.mode_handed_back == "AUTO_LOITER"
    assert vehicle.log["payload"]["opened_at"] is None  # aborted before the release
