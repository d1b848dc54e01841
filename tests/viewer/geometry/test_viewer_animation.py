"""The animated multicopter (viewer.geometry.animation): pose, payload, parcels, playback clock."""

import math

import numpy as np
import pytest
from made_up_plans import G, make_plan

from viewer.geometry import animation
from viewer.geometry.trajectory import Trajectory


def rotate(wxyz, v):
    """Rotate v by the unit quaternion wxyz (Hamilton), written out so the test owns it."""
    w, x, y, z = wxyz
    q = np.array([x, y, z])
    v = np.asarray(v, dtype=float)
    return v + 2.0 * np.cross(q, np.cross(q, v) + w * v)


@pytest.mark.parametrize(("heading", "pitch"), [(0, 0.0), (30, 0.4), (200, -0.3), (90, 1.2)])
def test_the_body_pitches_about_the_lateral_axis_of_the_plane(heading, pitch):
    psi = math.radians(heading)
    x_t = np.array([math.sin(psi), math.cos(psi), 0.0])
    up = np.array([0.0, 0.0, 1.0])
    rotation = animation.body_rotation(heading, pitch)
    np.testing.assert_allclose(rotation.T @ rotation, np.eye(3), atol=1e-12)
    assert np.linalg.det(rotation) == pytest.approx(1.0)
    # Thrust axis: sin(theta) x_T + cos(theta) e_z; positive pitch tilts it forward.
    np.testing.assert_allclose(rotation[:, 2], math.sin(pitch) * x_t + math.cos(pitch) * up)
    # The nose stays in the plane T, the lateral axis stays level.
    assert rotation[:, 0] @ np.cross(up, x_t) == pytest.approx(0.0, abs=1e-12)
    assert rotation[2, 1] == pytest.approx(0.0, abs=1e-12)


def test_the_pose_follows_the_trajectory_and_its_pitch(plan):
    trajectory = Trajectory.from_plan(plan)
    sample = plan.trajectory[17]
    position, wxyz = animation.vehicle_pose(trajectory, plan.heading_deg, sample.t_s)
    np.testing.assert_allclose(position, sample.position_m)
    psi = math.radians(plan.heading_deg)
    x_t = np.array([math.sin(psi), math.cos(psi), 0.0])
    expected_up = math.sin(sample.pitch_rad) * x_t + math.cos(sample.pitch_rad) * np.array(
        [0, 0, 1]
    )
    np.testing.assert_allclose(rotate(wxyz, [0, 0, 1]), expected_up, atol=1e-9)


def test_the_payload_is_aboard_until_the_release_then_gone(plan, pump_plan):
    trajectory = Trajectory.from_plan(plan)
    m_uav = plan.request.vehicle.mass_kg
    t_rel = plan.release.time_s
    assert animation.payload_aboard_fraction(trajectory, m_uav, t_rel - 0.5) == pytest.approx(1.0)
    assert animation.payload_aboard_fraction(trajectory, m_uav, t_rel + 0.5) == pytest.approx(0.0)
    # A pump empties linearly: half way through the release stage, half is left.
    pump = Trajectory.from_plan(pump_plan)
    middle = (pump_plan.release.time_s + pump_plan.release.end_time_s) / 2
    fraction = animation.payload_aboard_fraction(pump, pump_plan.request.vehicle.mass_kg, middle)
    assert fraction == pytest.approx(0.5, abs=0.07)


def test_the_released_payload_falls_ballistically_and_stays_where_it_lands(plan):
    trajectory = Trajectory.from_plan(plan)
    r = np.zeros(2) + 0.0  # the made-up plan's terrain is level along its heading
    release = plan.release
    assert len(animation.falling_parcels(trajectory, release, r, release.time_s - 0.1)) == 0
    dt = 0.5
    (p,) = animation.falling_parcels(trajectory, release, r, release.time_s + dt)
    p0, v0 = np.array(release.position_m), np.array(release.velocity_mps)
    np.testing.assert_allclose(p, p0 + v0 * dt - [0, 0, 0.5 * G * dt**2])
    # Long after the fall time it rests at the impact: the target, for this aimed release.
    (landed,) = animation.falling_parcels(trajectory, release, r, release.time_s + 10.0)
    np.testing.assert_allclose(landed, [0.0, 0.0, 0.0], atol=1e-9)


def test_a_gradual_release_streams_parcels(pump_plan):
    trajectory = Trajectory.from_plan(pump_plan)
    release = pump_plan.release
    times = animation.parcel_release_times(release)
    assert times[0] == release.time_s and times[-1] == release.end_time_s
    middle = (release.time_s + release.end_time_s) / 2
    during = animation.falling_parcels(trajectory, release, np.zeros(2), middle)
    after = animation.falling_parcels(trajectory, release, np.zeros(2), release.end_time_s + 1)
    assert 0 < len(during) < len(after) == len(times)


def test_the_model_is_a_hexacopter_with_red_rotors_in_front():
    rotors = animation.rotor_positions()
    assert len(rotors) == 6
    np.testing.assert_allclose(np.linalg.norm(rotors[:, :2], axis=1), animation.ARM_LENGTH_M)
    parts = {part.name: part for part in animation.multicopter_parts()}
    assert len(parts["rotors_front"].vertices) * 2 == len(parts["rotors_rear"].vertices)
    assert np.all(parts["rotors_front"].vertices[:, 0] > 0.0)
    assert np.all(parts["rotors_rear"].vertices[:, 0] < parts["rotors_front"].vertices[:, 0].min())
    for part in parts.values():
        assert part.faces.min() >= 0 and part.faces.max() < len(part.vertices)


def test_playback_plays_loops_pauses_and_scrubs():
    clock = animation.Playback()
    clock.load(start_s=0.0, duration_s=4.0)
    assert clock.advance(1.0) == 0.0  # paused
    clock.playing = True
    assert clock.advance(1.0) == pytest.approx(1.0)
    clock.speed = 2.0
    assert clock.advance(1.0) == pytest.approx(3.0)
    assert clock.advance(1.0) == pytest.approx(1.0)  # looped past the end
    assert clock.scrub(9.0) == pytest.approx(4.0)
    assert clock.scrub(-1.0) == pytest.approx(0.0)


def test_a_plan_that_recovers_still_poses():
    plan = make_plan(stuck_hits_terrain=False, heading_deg=300.0)
    trajectory = Trajectory.from_plan(plan)
    position, wxyz = animation.vehicle_pose(trajectory, plan.heading_deg, trajectory.t_s[-1] + 5)
    np.testing.assert_allclose(position, plan.trajectory[-1].position_m)
    assert np.linalg.norm(wxyz) == pytest.approx(1.0)
