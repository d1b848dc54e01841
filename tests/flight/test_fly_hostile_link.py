"""The executor against a spoilt link: garbage bytes, a flood, no COMMAND_ACK, a NaN position.

Each flight runs through :class:`hostile_link.HostileLink` between the executor and the
simulated PX4, in a thread that must end within a bound: the executor flies, aborts or
refuses with its reason in the report, and never hangs or raises.
"""

from __future__ import annotations

import threading
import time

from flying import SimVehicle
from hostile_link import HostileLink, Spoil

from flight.executor.executor import Executor
from flight.executor.report import FlightReport
from flight.mavlink.options import FlyOptions
from flight.simulator.config import Faults

BOUND_S = 60.0


def fly_spoilt(plan, tmp_path, spoil: Spoil, faults: Faults | None = None) -> FlightReport:
    """Fly ``plan`` on the simulated PX4 through a relay that spoils the vehicle's side."""
    answers: list[FlightReport | BaseException] = []
    with SimVehicle(plan, "px4", tmp_path, faults=faults) as vehicle:
        with HostileLink(vehicle.port, spoil) as link:
            # The relay shares this process (and its GIL) with the executor: a link timeout
            # of 1 s keeps a loaded machine's pauses from reading as a lost link.
            options = FlyOptions(
                stack="px4", hold_s=0.3, prestream_s=0.5, connect_timeout_s=5, link_timeout_s=1.0
            )

            def run() -> None:
                try:
                    answers.append(Executor(plan, link.url, options).run())
                except BaseException as exc:  # noqa: BLE001 - what the test looks for
                    answers.append(exc)

            flight = threading.Thread(target=run, daemon=True)
            flight.start()
            flight.join(BOUND_S)
            assert not flight.is_alive(), f"the executor hung ({link.sent})"
        vehicle.stop()
    (answer,) = answers
    assert isinstance(answer, FlightReport), f"the executor raised {answer!r}"
    return answer


def test_garbage_datagrams_between_the_vehicles_messages_do_not_stop_the_flight(
    paper_plan, tmp_path
):
    report = fly_spoilt(paper_plan, tmp_path, Spoil(garbage_hz=100.0))
    assert report.outcome == "flown", report.reasons
    assert report.release is not None and report.release.confirmed


def test_a_flood_of_valid_messages_aborts_with_its_reason_not_a_stalled_loop(paper_plan, tmp_path):
    report = fly_spoilt(paper_plan, tmp_path, Spoil(flood_from_s=1.0))
    assert report.outcome in ("aborted", "refused"), report.outcome
    # Flooded, or the vehicle's own messages drowned (the socket's buffer overflows).
    words = ("link flooded", "link is flooded", "link lost", "no LOCAL_POSITION_NED", "in time")
    words += ("answered no answer",)  # the mode switch's ACK drowned in the flood
    # ... or the heartbeat that shows the new mode did (seen on a loaded machine): refused.
    words += ("nothing flown",)
    assert any(w in report.reasons[0] for w in words), report.reasons


def test_a_vehicle_that_never_acks_is_not_flown(paper_plan, tmp_path):
    report = fly_spoilt(paper_plan, tmp_path, Spoil(drop_acks=True))
    assert report.outcome == "aborted", report.outcome
    assert "DO_SET_MODE OFFBOARD answered no answer" in report.reasons[0], report.reasons


def test_a_nan_position_aborts_the_flight(paper_plan, tmp_path):
    report = fly_spoilt(paper_plan, tmp_path, Spoil(nan_position_at_s=3.0))
    assert report.outcome == "aborted", report.outcome
    assert "LOCAL_POSITION_NED with non-finite values (nan" in report.reasons[0], report.reasons


def test_noise_datagrams_queued_before_a_heartbeat_do_not_hide_it():
    """pymavlink's UDP reader takes one datagram a call and answers None when it held no
    whole message (a frame begun): one pump must read past 40 such datagrams to the
    heartbeat behind them."""
    import socket

    from service_harness import free_port

    from flight.mavlink.connection import mavutil
    from flight.mavlink.link import Link

    port = free_port()
    link = Link(f"udpin:127.0.0.1:{port}", FlyOptions(stack="px4"))
    sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        for _ in range(40):
            # MAVLink 2's magic and a length of 200, then too few bytes: a frame begun.
            sender.sendto(bytes([0xFD, 200, 0, 0, 0, 1, 1]) + b"noise", ("127.0.0.1", port))
        encoder = mavutil().mavlink.MAVLink(None, srcSystem=7, srcComponent=1)
        encoder.WIRE_PROTOCOL_VERSION = "2.0"
        heartbeat = encoder.heartbeat_encode(2, 12, 0, 0, 4).pack(encoder)  # a quad on PX4
        sender.sendto(heartbeat, ("127.0.0.1", port))
        time.sleep(0.2)  # every datagram in the socket's buffer before the one pump
        link.pump()
    finally:
        sender.close()
        link.connection.close()
    assert link.state.system_id == 7
