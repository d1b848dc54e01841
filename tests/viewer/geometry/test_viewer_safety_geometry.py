"""A plan's safety as geometry (viewer.geometry.safety): what is drawn from which fields."""

import math

import numpy as np
from made_up_plans import make_plan
from safe_plans import with_safety

from viewer.geometry import safety as sg
from viewer.geometry.terrain import gradient


def _ground(plan, xy):
    terrain = plan.request.environment.terrain
    return np.asarray(xy) @ gradient(terrain.grade_percent, terrain.uphill_bearing_deg)


def test_a_plain_plan_has_no_branch_and_no_ghost(plan):
    assert sg.failsafe_branch(plan) is None
    assert sg.conventional_path(plan) is None
    assert sg.plume_mesh(plan) is None


def test_the_branch_starts_at_the_release_and_follows_the_failsafe_samples(plan):
    safe = with_safety(plan)
    branch = sg.failsafe_branch(safe)
    failsafe = [s.position_m for s in safe.failsafe_trajectory if s.stage == "failsafe"]
    # The first point is the release state the branch leaves from; then every branch sample.
    assert np.allclose(
        branch.points_m[0],
        [s.position_m for s in safe.trajectory if s.t_s <= safe.release.time_s][-1],
    )
    assert np.allclose(branch.points_m[1:], failsafe)
    assert len(branch.beads_m) >= 2


def test_the_branch_is_teal_and_labelled_with_its_least_clearance_when_it_survives(plan):
    safe = with_safety(plan, survives=True)
    branch = sg.failsafe_branch(safe)
    points = np.array([s.position_m for s in sg.branch_samples(safe)])
    clearance = points[:, 2] - _ground(safe, points[:, :2])
    k = int(np.argmin(clearance))
    assert branch.survives is True and branch.color == sg.FAILSAFE_SURVIVES_COLOR
    assert np.allclose(branch.lowest_m, points[k])
    assert math.isclose(branch.lowest_clearance_m, clearance[k])
    refly = safe.verification.release_failure.min_clearance_m  # the verdict's figure
    assert branch.label == f"stuck payload: survives, re-flown {refly:.1f} m clear"


def test_the_branch_is_crimson_and_says_crash_when_the_re_flight_crashes(plan):
    branch = sg.failsafe_branch(with_safety(plan, survives=False))
    assert branch.survives is False and branch.color == sg.FAILSAFE_CRASH_COLOR
    assert "crashes" in branch.label


def test_the_plume_is_the_exposures_cylinder_standing_on_the_slope():
    plan = make_plan(grade_percent=30.0, uphill_bearing_deg=45.0)
    safe = with_safety(plan, radius_m=7.5)
    (vertices, faces), radius, height = sg.plume_mesh(safe)
    assert (radius, height) == (7.5, safe.exposure.plume_height_m)
    n = sg.PLUME_SEGMENTS
    foot, top = vertices[:n], vertices[n : 2 * n]
    assert np.allclose(np.hypot(foot[:, 0], foot[:, 1]), 7.5)
    assert np.allclose(foot[:, 2], _ground(safe, foot[:, :2]))  # the foot on the terrain
    assert np.allclose(top[:, 2] - foot[:, 2], height)  # the plume top above the ground
    assert faces.max() == len(vertices) - 1 and faces.shape[1] == 3


def test_the_ghost_is_the_conventional_trajectory_and_a_thin_ribbon_along_it(plan):
    safe = with_safety(plan)
    path = sg.conventional_path(safe)
    assert np.allclose(path, [s.position_m for s in safe.conventional.trajectory])
    vertices, faces = sg.ribbon_cross(path, half_width_m=0.1)
    n = len(path)
    assert vertices.shape == (4 * n, 3) and faces.shape == (4 * (n - 1), 3)
    # Every vertex is the path moved by the half width, up/down or sideways.
    offsets = np.linalg.norm(vertices - np.tile(path, (4, 1)), axis=1)
    assert np.allclose(offsets, 0.1)
    assert np.allclose(sg.conventional_release(safe), safe.conventional.release.position_m)


def test_no_ghost_when_the_conventional_drop_has_no_plan(plan):
    safe = with_safety(plan)
    failed = safe.conventional.model_copy(update={"status": "infeasible", "trajectory": None})
    assert sg.conventional_path(safe.model_copy(update={"conventional": failed})) is None
