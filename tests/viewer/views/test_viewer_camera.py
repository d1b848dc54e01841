"""viewer.views.camera: what a framed view must hold, and the field of view it fits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from viewer.geometry import manoeuvre
from viewer.views.camera import narrower_fov, plan_points


def test_plan_points_hold_the_path_target_arc_and_stuck_path(plan):
    geometry = manoeuvre.plan_geometry(plan)
    target = np.array([10.0, -5.0, 2.0])
    points = plan_points(geometry, target)
    path = geometry.path_segments.reshape(-1, 3)
    arc = geometry.payload_arc
    failure = geometry.failure_segments.reshape(-1, 3)
    assert len(points) == len(path) + 1 + len(arc) + len(failure)
    np.testing.assert_allclose(points[: len(path)], path + target)
    np.testing.assert_allclose(points[len(path)], target)  # The target itself.
    np.testing.assert_allclose(points[-len(failure) :], failure + target)


def test_a_wide_window_is_fitted_by_its_vertical_field_of_view():
    assert narrower_fov(1.0, aspect=2.0) == 1.0


def test_a_tall_window_is_fitted_by_its_horizontal_field_of_view():
    fov = narrower_fov(1.0, aspect=0.5)
    assert fov == pytest.approx(2.0 * math.atan(math.tan(0.5) * 0.5))
    assert fov < 1.0


def test_the_release_zone_leaves_the_approach_out(plan):
    import numpy as np

    from viewer.geometry import manoeuvre
    from viewer.views import camera as cam

    geometry = manoeuvre.plan_geometry(plan)
    zone = cam.release_zone_points(geometry, np.zeros(3))
    whole = cam.plan_points(geometry, np.zeros(3))
    assert np.ptp(zone[:, :2], axis=0).max() < np.ptp(whole[:, :2], axis=0).max()
    assert any(np.allclose(p, geometry.release.position_m) for p in zone)
