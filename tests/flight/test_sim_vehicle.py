"""The simulated vehicle, seen from outside: an independent client, and the stacks' own rules.

MAVSDK (C++ MAVSDK behind its Python wheel, nothing of pymavlink) must see it
as a vehicle: an autopilot, its flight mode, armed, in the air, its position.
The rules the executor meets are then checked from a bare pymavlink client:
PX4 refuses OFFBOARD without a setpoint stream above 2 Hz and leaves it
COM_OF_LOSS_T after the stream stops; its gripper answers IN_PROGRESS, then
ACCEPTED after PD_GRIPPER_TO; ArduPilot takes setpoints in GUIDED only;
integers in PARAM_VALUE are PX4's bytewise, ArduPilot's cast.
"""

from __future__ import annotations

import struct
import time

import numpy as np
import pytest
from flying import SimVehicle

from flight.mavlink.connection import mavutil
from flight.mavlink.reference import PVA

MAV_RESULT_ACCEPTED, MAV_RESULT_TEMPORARILY_REJECTED, MAV_RESULT_IN_PROGRESS = 0, 1, 5


@pytest.mark.parametrize("stack", ["px4", "ardupilot"])
def test_mavsdk_sees_a_vehicle(paper_plan, tmp_path, stack):
    import mavsdk  # the test extra pins it (MAVSDK from PyPI, the independent client)
    from mavsdk.plugins.telemetry import FlightMode, Telemetry

    with SimVehicle(paper_plan, stack, tmp_path, listen=False) as vehicle:
        client = mavsdk.Mavsdk(
            mavsdk.Configuration.create_with_component_type(mavsdk.ComponentType.GROUND_STATION)
        )
        try:
            client.add_any_connection(f"udpin://127.0.0.1:{vehicle.port}")
            system = client.first_autopilot(20.0)
            assert system is not None, "MAVSDK found no autopilot"
            telemetry = Telemetry(system)

            def seen() -> tuple:
                return telemetry.flight_mode(), telemetry.armed(), telemetry.in_air()

            deadline = time.monotonic() + 10.0
            while time.monotonic() < deadline and seen() != (FlightMode.HOLD, True, True):
                time.sleep(0.2)
            # Hold (PX4's AUTO_LOITER, ArduPilot's LOITER), armed, in the air.
            assert seen() == (FlightMode.HOLD, True, True)
            ned = telemetry.position_velocity_ned().position
            seen = [ned.north_m, ned.east_m, ned.down_m]
            assert seen == pytest.approx(vehicle.config.start_ned_m, abs=0.05)
        finally:
            client.destroy()


def _client(vehicle: SimVehicle):
    link = mavutil().mavlink_connection(vehicle.url, source_system=245, source_component=191)
    link.mav.heartbeat_send(18, 8, 0, 0, 4)
    assert link.wait_heartbeat(timeout=10) is not None
    return link


def _ack(link, command: int, timeout: float = 3.0) -> int | None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        msg = link.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.2)
        if msg is not None and msg.command == command:
            return int(msg.result)
    return None


def _setpoint(link, position) -> None:
    link.mav.set_position_target_local_ned_send(0, 1, 1, 1, PVA, *position, *[0.0] * 8)


def test_px4_offboard_needs_a_stream_and_leaves_when_it_stops(paper_plan, tmp_path):
    with SimVehicle(paper_plan, "px4", tmp_path) as vehicle:
        link = _client(vehicle)
        offboard = (176, 0, 1, 6, 0, 0, 0, 0, 0)
        link.mav.command_long_send(1, 1, *offboard)
        assert _ack(link, 176) == MAV_RESULT_TEMPORARILY_REJECTED  # no stream yet
        for _ in range(10):  # 10 Hz for a second
            _setpoint(link, vehicle.config.start_ned_m)
            time.sleep(0.1)
        link.mav.command_long_send(1, 1, *offboard)
        assert _ack(link, 176) == MAV_RESULT_ACCEPTED
        time.sleep(2.0)  # the stream stops: COM_OF_LOSS_T (1 s) later it holds
        link.close()
        vehicle.stop()
    modes = vehicle.events("mode")
    assert [m["mode"] for m in modes] == ["OFFBOARD", "AUTO_LOITER"]
    assert modes[1]["by"] == "failsafe"
    last_setpoint = vehicle.setpoints()[-1, 0]
    assert modes[1]["t"] - last_setpoint == pytest.approx(1.0, abs=0.1)


def test_px4_gripper_answers_in_progress_then_accepted(paper_plan, tmp_path):
    params = {"PD_GRIPPER_EN": 1, "PD_GRIPPER_TO": 0.3}
    with SimVehicle(paper_plan, "px4", tmp_path, params=params) as vehicle:
        link = _client(vehicle)
        link.mav.command_long_send(1, 1, 211, 0, 1, 0, 0, 0, 0, 0, 0)
        assert _ack(link, 211) == MAV_RESULT_IN_PROGRESS
        assert _ack(link, 211) == MAV_RESULT_ACCEPTED
        link.mav.param_request_read_send(1, 1, b"PD_GRIPPER_EN", -1)
        value = link.recv_match(type="PARAM_VALUE", blocking=True, timeout=3)
        assert value.param_type == 6  # INT32, its bits in the float (PX4's bytewise encoding)
        assert struct.unpack("<i", struct.pack("<f", value.param_value))[0] == 1
        link.close()
        vehicle.stop()
    assert vehicle.log["payload"]["left_at"] is not None


def test_ardupilot_takes_setpoints_in_guided_only(paper_plan, tmp_path):
    with SimVehicle(paper_plan, "ardupilot", tmp_path) as vehicle:
        link = _client(vehicle)
        aside = np.array(vehicle.config.start_ned_m) + [5.0, 0.0, 0.0]
        _setpoint(link, aside)  # in LOITER: not taken
        link.mav.command_long_send(1, 1, 176, 0, 1, 4, 0, 0, 0, 0, 0)
        assert _ack(link, 176) == MAV_RESULT_ACCEPTED  # GUIDED needs no stream
        for _ in range(5):
            _setpoint(link, aside)
            time.sleep(0.1)
        link.mav.param_request_read_send(1, 1, b"GRIP_ENABLE", -1)
        value = link.recv_match(type="PARAM_VALUE", blocking=True, timeout=3)
        assert value.param_type == 6 and value.param_value == 1.0  # cast, not bytewise
        link.close()
        vehicle.stop()
    taken = [row[-1] for row in vehicle.log["setpoints"]]
    assert taken[0] is False and all(taken[1:])
