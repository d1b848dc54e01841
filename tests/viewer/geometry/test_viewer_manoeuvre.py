"""A plan as geometry (viewer.geometry.manoeuvre and .ballistics): path, markers, arcs, failure."""

import math

import numpy as np
import pytest
from made_up_plans import G, make_plan

from viewer.geometry import ballistics, manoeuvre


def gradient_of(plan):
    t = plan.request.environment.terrain
    b = math.radians(t.uphill_bearing_deg)
    return t.grade_percent / 100.0 * np.array([math.sin(b), math.cos(b)])


def test_stage_colours_are_the_papers_fig_3():
    red, green, black = (manoeuvre.STAGE_COLORS[s] for s in ("approach", "release", "recovery"))
    assert red[0] > 150 and red[1] < 80 and red[2] < 80
    assert green[1] > 120 and green[0] < 80 and green[2] < 120
    assert max(black) < 40


def test_path_joins_the_samples_and_takes_each_start_samples_stage_colour(pump_plan):
    geometry = manoeuvre.plan_geometry(pump_plan)
    positions = np.array([s.position_m for s in pump_plan.trajectory])
    stages = [s.stage for s in pump_plan.trajectory]
    assert geometry.path_segments.shape == (len(positions) - 1, 2, 3)
    np.testing.assert_allclose(geometry.path_segments[:, 0], positions[:-1])
    np.testing.assert_allclose(geometry.path_segments[:, 1], positions[1:])
    for k, stage in enumerate(stages[:-1]):
        assert tuple(geometry.path_colors[k, 0]) == manoeuvre.STAGE_COLORS[stage]
        assert tuple(geometry.path_colors[k, 1]) == manoeuvre.STAGE_COLORS[stage]
    # All three stages are on screen.
    assert {tuple(c) for c in geometry.path_colors[:, 0]} == set(manoeuvre.STAGE_COLORS.values())


def test_ballistic_arc_starts_at_the_release_and_ends_at_the_target(plan):
    # The made-up release is aimed: p + v t_ff = 0 and z + v_z t_ff - g t_ff^2 / 2 = 0.
    geometry = manoeuvre.plan_geometry(plan)
    arc = geometry.payload_arc
    np.testing.assert_allclose(arc[0], plan.release.position_m)
    np.testing.assert_allclose(arc[-1], [0.0, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(geometry.impact.position_m, arc[-1])


def test_ballistic_arc_is_a_drag_free_parabola_ending_on_sloped_terrain():
    r = np.array([0.3, -0.2])
    p0, v0 = np.array([-10.0, 4.0, 12.0]), np.array([9.0, -2.0, 1.5])
    arc = ballistics.arc(p0, v0, r, samples=30)
    heights = arc[:, 2] - arc[:, :2] @ r
    assert heights[-1] == pytest.approx(0.0, abs=1e-9)
    assert np.all(heights[:-1] > 0.0)
    # Constant horizontal velocity: the horizontal track is a straight line along v0.
    offsets = arc[:, :2] - p0[:2]
    cross = offsets[:, 0] * v0[1] - offsets[:, 1] * v0[0]
    np.testing.assert_allclose(cross, 0.0, atol=1e-9)
    # z(t) = z0 + vz t - g t^2/2 with t recovered from the horizontal travel.
    t = offsets[:, 0] / v0[0]
    np.testing.assert_allclose(arc[:, 2], p0[2] + v0[2] * t - 0.5 * G * t**2, atol=1e-9)


def test_fall_time_of_a_parcel_dropped_from_rest_over_flat_ground():
    h = 20.0
    assert ballistics.fall_time([0, 0, h], [0, 0, 0], np.zeros(2)) == pytest.approx(
        math.sqrt(2 * h / G)
    )
    assert ballistics.fall_time([0, 0, -1.0], [0, 0, 0], np.zeros(2)) == 0.0


def test_heading_arrow_starts_at_the_entry_along_x_t(plan):
    geometry = manoeuvre.plan_geometry(plan)
    start, end = geometry.heading_arrow
    np.testing.assert_allclose(start, plan.entry.position_m)
    psi = math.radians(plan.heading_deg)
    direction = (end - start) / np.linalg.norm(end - start)
    np.testing.assert_allclose(direction, [math.sin(psi), math.cos(psi), 0.0], atol=1e-12)
    np.testing.assert_allclose(geometry.entry.position_m, plan.entry.position_m)


def test_footprint_shows_every_parcel_and_the_centroid(pump_plan):
    geometry = manoeuvre.plan_geometry(pump_plan)
    np.testing.assert_allclose(geometry.footprint_points, pump_plan.footprint.parcels_m)
    np.testing.assert_allclose(
        geometry.footprint_centroid.position_m, pump_plan.footprint.centroid_m
    )
    # Gradual release: the last parcel leaves at end_time_s, from the vehicle's state then.
    t_end = pump_plan.release.end_time_s
    times = np.array([s.t_s for s in pump_plan.trajectory])
    positions = np.array([s.position_m for s in pump_plan.trajectory])
    expected_start = [np.interp(t_end, times, positions[:, k]) for k in range(3)]
    np.testing.assert_allclose(geometry.last_parcel_arc[0], expected_start, atol=1e-9)
    r = gradient_of(pump_plan)
    last = geometry.last_parcel_arc[-1]
    assert last[2] == pytest.approx(float(last[:2] @ r), abs=1e-9)


def test_immediate_release_has_no_footprint_and_no_second_arc(plan):
    geometry = manoeuvre.plan_geometry(plan)
    assert geometry.footprint_points is None
    assert geometry.last_parcel_arc is None


def test_the_stuck_payload_path_ends_at_the_given_impact_in_the_warning_colour(plan):
    failure = plan.verification.release_failure
    assert failure.hits_terrain
    geometry = manoeuvre.plan_geometry(plan)
    np.testing.assert_allclose(geometry.failure_segments[-1, 1], failure.impact_m)
    np.testing.assert_allclose(geometry.failure_segments[0, 0], failure.path_m[0])
    # Every drawn point before the impact is above the terrain.
    r = gradient_of(plan)
    points = geometry.failure_segments[:, 0]
    assert np.all(points[:, 2] - points[:, :2] @ r > 0.0)
    assert geometry.failure_color == manoeuvre.FAILURE_WARNING_COLOR
    np.testing.assert_allclose(geometry.failure_impact.position_m, failure.impact_m)


def test_a_stuck_path_that_recovers_is_grey_and_has_no_crash_marker():
    plan = make_plan(stuck_hits_terrain=False)
    geometry = manoeuvre.plan_geometry(plan)
    assert geometry.failure_color == manoeuvre.FAILURE_SAFE_COLOR
    assert geometry.failure_color != manoeuvre.FAILURE_WARNING_COLOR
    assert geometry.failure_impact is None
    np.testing.assert_allclose(
        geometry.failure_segments[-1, 1], plan.verification.release_failure.path_m[-1]
    )


def test_min_clearance_marker_sits_where_the_verification_says(plan):
    geometry = manoeuvre.plan_geometry(plan)
    np.testing.assert_allclose(
        geometry.min_clearance.position_m, plan.verification.min_clearance_position_m
    )
    assert f"{plan.verification.min_clearance_m:.1f} m" in geometry.min_clearance.label


def test_a_plan_without_a_path_says_why(plan):
    infeasible = plan.model_copy(
        update={
            "status": "infeasible",
            "reason": "too heavy",
            "heading_deg": None,
            "trajectory": [],
        }
    )
    with pytest.raises(ValueError, match="too heavy"):
        manoeuvre.plan_geometry(infeasible)


@pytest.mark.parametrize("heading", [0.0, 75.0, 180.0, 290.0])
def test_side_view_sees_the_vehicle_fly_from_left_to_right(plan, heading):
    points = np.array([s.position_m for s in plan.trajectory])
    camera, look_at = manoeuvre.side_view(points, heading, fov_rad=1.0)
    psi = math.radians(heading)
    x_t = np.array([math.sin(psi), math.cos(psi), 0.0])
    view = (look_at - camera) / np.linalg.norm(look_at - camera)
    # Screen right is view x up; it must point along the heading, like the paper's Fig. 3.
    right = np.cross(view, [0.0, 0.0, 1.0])
    assert right @ x_t > 0.9 * np.linalg.norm(right)
    assert camera[2] > look_at[2]  # from above the ground
    # Every point is inside the frustum of a 1 rad field of view, on both screen axes.
    offsets = points - camera
    depth = offsets @ view
    screen_x = right / np.linalg.norm(right)
    screen_y = np.cross(screen_x, view)
    assert np.all(np.abs(offsets @ screen_x) <= depth * math.tan(0.5))
    assert np.all(np.abs(offsets @ screen_y) <= depth * math.tan(0.5))
    # ... and stands no farther back than its margin: any closer, a point drops out.
    closer = look_at + (camera - look_at) / (1.05 * manoeuvre.FRAME_MARGIN)
    offsets = points - closer
    depth = offsets @ view
    outside = (np.abs(offsets @ screen_x) > depth * math.tan(0.5)) | (
        np.abs(offsets @ screen_y) > depth * math.tan(0.5)
    )
    assert outside.any()


def test_side_view_looks_at_a_hillside_from_below(plan):
    points = np.array([s.position_m for s in plan.trajectory])
    heading = 300.0
    psi = math.radians(heading)
    right = np.array([math.cos(psi), -math.sin(psi)])
    r = 0.5 * right  # 50 % grade rising to the right of the heading
    camera, look_at = manoeuvre.side_view(points, heading, r)
    # The camera stands on the downhill (left) side, above the terrain there.
    assert float((camera - look_at)[:2] @ right) < 0.0
    assert camera[2] > float(r @ camera[:2])
    # Gentle slopes keep the paper's left-to-right view.
    camera, look_at = manoeuvre.side_view(points, heading, 0.1 * right)
    assert float((camera - look_at)[:2] @ right) > 0.0
