"""The executor's parts as pure functions: frames, modes, the command protocol, the release
trigger, the stuck-payload check. No sockets, milliseconds each."""

from __future__ import annotations

import math

import numpy as np
import pymap3d
import pytest

from flight.executor.payload_check import StuckDetector
from flight.executor.release import ReleaseTrigger
from flight.mavlink.commands import CommandTracker
from flight.mavlink.frames import (
    LocalFrame,
    Origin,
    PlacementError,
    Plane,
    enu_to_ned,
    ned_to_enu,
    origin_of_home,
    target_ned_m,
)
from flight.mavlink.modes import stack_modes
from flight.mavlink.vehicle_state import Sample
from planner.model.constants import GRAVITY_MPS2
from planner.terrain import geoid

TARGET = {"lat_deg": 47.0, "lon_deg": 8.0, "alt_m": 450.0, "alt_datum": "amsl"}


def test_the_target_is_placed_from_the_ekf_origin():
    lat, lon, alt = pymap3d.ned2geodetic(-70.0, -70.0, 3.0, 47.0, 8.0, 450.0)
    origin = Origin(lat, lon, alt)
    ned = target_ned_m(TARGET, origin)
    # The tangent planes at two points 99 m apart differ by millimetres.
    assert ned == pytest.approx([70.0, 70.0, -3.0], abs=5e-3)
    frame = LocalFrame(ned)
    assert frame.to_plan(frame.to_local([1.0, 2.0, 3.0])) == pytest.approx([1.0, 2.0, 3.0])
    assert ned_to_enu(enu_to_ned([1.0, 2.0, 3.0])) == pytest.approx([1.0, 2.0, 3.0])
    assert enu_to_ned([1.0, 2.0, 3.0]) == pytest.approx([2.0, 1.0, -3.0])


def test_an_ellipsoidal_target_is_lowered_to_the_origins_datum():
    assert geoid.available()
    ellipsoidal = {"lat_deg": 47.0, "lon_deg": 8.0, "alt_m": 500.0}
    origin = Origin(47.0, 8.0, 400.0)  # GPS_GLOBAL_ORIGIN: above mean sea level
    n = float(geoid.undulation_m(47.0, 8.0)[0])
    assert target_ned_m(ellipsoidal, origin)[2] == pytest.approx(-(100.0 - n), abs=1e-3)


def test_no_target_is_a_placement_error_in_words():
    with pytest.raises(PlacementError, match="no request.target"):
        target_ned_m(None, Origin(47.0, 8.0, 400.0))


def test_the_origin_from_home_position():
    home = pymap3d.ned2geodetic(10.0, -5.0, -2.0, 47.0, 8.0, 400.0)
    origin = origin_of_home(*home, (10.0, -5.0, -2.0))
    assert (origin.lat_deg, origin.lon_deg) == pytest.approx((47.0, 8.0), abs=1e-9)
    assert origin.alt_amsl_m == pytest.approx(400.0, abs=1e-3)


def test_modes_are_the_stacks_encoding():
    px4, copter = stack_modes("px4"), stack_modes("ardupilot")
    assert px4.custom_mode("OFFBOARD") == 6 << 16
    assert px4.custom_mode("AUTO_LOITER") == (4 << 16) | (3 << 24)
    assert px4.name(px4.custom_mode("AUTO_LOITER")) == "AUTO_LOITER"
    assert px4.set_mode_params("OFFBOARD") == (1.0, 6.0, 0.0)
    assert copter.custom_mode("GUIDED") == 4 and copter.name(5) == "LOITER"
    assert copter.mode_of_command(1, 4, 0) == "GUIDED" and copter.mode_of_command(0, 4, 0) is None
    with pytest.raises(ValueError, match="px4, ardupilot"):
        stack_modes("inav")


class _Link:
    def __init__(self) -> None:
        self.sent: list[tuple] = []
        self.mav = self

    def command_long_send(self, *fields: float) -> None:
        self.sent.append(fields)


class _Ack:
    def __init__(self, command: int, result: int) -> None:
        self.command, self.result = command, result


def test_an_unanswered_command_is_resent_with_its_confirmation_then_given_up():
    link = _Link()
    tracker = CommandTracker(link, 1, 1)
    cmd = tracker.send(0.0, 211, (1.0, 0.0), retry_s=0.1, retries=2)
    for now in (0.05, 0.11, 0.22, 0.33, 0.44):
        tracker.tick(now)
    assert [fields[3] for fields in link.sent] == [0, 1, 2]  # confirmation counts the resends
    assert cmd.gave_up and cmd.done and cmd.result_name() == "no answer"


def test_in_progress_is_an_answer_not_an_end():
    tracker = CommandTracker(_Link(), 1, 1)
    cmd = tracker.send(0.0, 211, (1.0, 0.0), retry_s=0.1, retries=2)
    tracker.on_ack(_Ack(211, 5), 0.01)
    tracker.tick(0.5)
    assert not cmd.done and len(cmd.sent_at) == 1  # answered: not resent
    tracker.on_ack(_Ack(211, 0), 3.0)
    assert cmd.done and cmd.result_name() == "ACCEPTED"


def _plane() -> Plane:
    return Plane(np.array([0.0, 1.0, 0.0]), np.array([-1.0, 0.0, 0.0]), 0.0, 0.0)


def test_the_trigger_fires_the_latency_early():
    """Level flight north at 10 m/s, 5 m up: the payload must leave where it lands on the
    target, 10 m x sqrt(2 h / g) short of it; the command goes out 20 ms before."""
    trigger = ReleaseTrigger(_plane(), aim=0.0, latency_s=0.02)
    fall = math.sqrt(2 * 5.0 / GRAVITY_MPS2)
    leave_at = (30.0 - 10.0 * fall) / 10.0  # from y = -30 at t = 0
    fired = None
    for k in range(400):
        t = k * 0.02
        p, v = np.array([0.0, -30.0 + 10.0 * t, 5.0]), np.array([0.0, 10.0, 0.0])
        wait = trigger.update(t, 2.2, p, v, np.zeros(3), age=0.0)  # armed from 1.7 s
        if wait is not None and wait <= 0.02:
            fired = t + wait
            break
    assert fired == pytest.approx(leave_at - 0.02, abs=2e-3)


def _sample(t: float, vz: float, thrust_fraction: float) -> Sample:
    return Sample(t, np.zeros(3), np.array([0.0, 0.0, vz]), (0.0, 0.0, 0.0), thrust_fraction)


@pytest.mark.parametrize("mass, verdict", [(3.87, "stuck"), (3.02, "released")])
def test_the_mass_from_thrust_and_acceleration(mass, verdict):
    """Hover thrust for 3.87 kg: a 3.02 kg vehicle climbs at f/m - g, a 3.87 kg one holds."""
    thrust = 3.87 * GRAVITY_MPS2
    up = np.array([0.0, 0.0, -1.0])
    detector = StuckDetector(51.0, 0.0, np.zeros(3), 3.87, 0.0, expected_drop_kg=0.85)
    climb = thrust / mass - GRAVITY_MPS2
    samples = [_sample(t, -climb * t, thrust / 51.0) for t in np.arange(0.0, 0.3, 0.02)]
    result = None
    for i in range(2, len(samples) + 1):
        result = detector.update(samples[:i], up, samples[i - 1].at)
    assert result == verdict
    assert np.median([m for _, m in detector.estimates]) == pytest.approx(mass, abs=0.05)


def test_a_heard_position_is_judged_against_the_setpoint_of_its_time():
    # A real link on loopback (nothing listens: sending is all it does here), its own clock.
    from flight.mavlink.link import SENT_KEPT, Link
    from flight.mavlink.options import FlyOptions
    from flight.mavlink.reference import Setpoint

    now = [0.0]
    link = Link("udpout:127.0.0.1:9", FlyOptions(), clock=lambda: now[0])
    try:
        assert link.sent_at(0.0) is None  # nothing sent yet
        for i in range(SENT_KEPT + 10):  # a setpoint every 20 ms, 15 m/s north
            now[0] = 0.02 * i
            link.send_setpoint(Setpoint(np.array([0.3 * i, 0.0, -20.0]), *np.zeros((2, 3)), 0.0))
        # A position heard 0.25 s ago is judged against what was sent then: 13 setpoints back
        # (the one sent 0.26 s ago, the last by then), 3.9 m behind the newest.
        then = link.sent_at(now[0] - 0.25)
        assert then is not None and link.last_sent is not None
        assert link.last_sent.position[0] - then.position[0] == pytest.approx(3.9)
        assert link.sent_at(now[0]) is link.last_sent
        # Only SENT_KEPT are kept: older than those is not judged at all.
        assert link.sent_at(0.02 * 9) is None and link.sent_at(0.02 * 10) is not None
    finally:
        link.connection.close()
