"""The terrain plane, its mesh, grid, ring, compass and ray picking (viewer.geometry.terrain)."""

import math

import numpy as np
import pytest

from viewer.geometry import terrain

SLOPES = [(0.0, 0.0), (20.0, 0.0), (50.0, 90.0), (35.0, 225.0), (100.0, 310.0)]


def expected_gradient(grade_percent, bearing_deg):
    b = math.radians(bearing_deg)
    return grade_percent / 100.0 * np.array([math.sin(b), math.cos(b)])


@pytest.mark.parametrize(("grade", "bearing"), SLOPES)
def test_mesh_vertices_lie_on_the_plane_through_the_origin(grade, bearing):
    r_expected = expected_gradient(grade, bearing)
    r = terrain.gradient(grade, bearing)
    np.testing.assert_allclose(r, r_expected, atol=1e-12)

    mesh = terrain.terrain_mesh(r, center_xy=(10.0, -20.0), half_size_m=50.0, cells=6)
    x, y, z = mesh.vertices.T
    np.testing.assert_allclose(z, r_expected[0] * x + r_expected[1] * y, atol=1e-9)
    # The patch is the requested square around the centre.
    assert x.min() == pytest.approx(-40.0) and x.max() == pytest.approx(60.0)
    assert y.min() == pytest.approx(-70.0) and y.max() == pytest.approx(30.0)
    assert len(mesh.vertices) == 7 * 7
    assert mesh.faces.shape == (2 * 6 * 6, 3)
    assert mesh.faces.min() == 0 and mesh.faces.max() == len(mesh.vertices) - 1


@pytest.mark.parametrize(("grade", "bearing"), SLOPES[1:])
def test_terrain_rises_along_the_uphill_bearing(grade, bearing):
    r = terrain.gradient(grade, bearing)
    b = math.radians(bearing)
    uphill = np.array([math.sin(b), math.cos(b)])
    across = np.array([math.cos(b), -math.sin(b)])
    origin = np.array([3.0, 4.0])
    # One metre uphill climbs grade/100 metres; one metre across stays level.
    assert terrain.height(r, origin + uphill) - terrain.height(r, origin) == pytest.approx(
        grade / 100.0
    )
    assert terrain.height(r, origin + across) == pytest.approx(terrain.height(r, origin))


def test_mesh_faces_face_up():
    r = terrain.gradient(60.0, 45.0)
    mesh = terrain.terrain_mesh(r, (0.0, 0.0), 20.0, cells=3)
    a, b, c = (mesh.vertices[mesh.faces[:, k]] for k in range(3))
    normals = np.cross(b - a, c - a)
    assert np.all(normals[:, 2] > 0.0)


def test_grid_lines_follow_the_slope_just_above_it():
    r = terrain.gradient(40.0, 200.0)
    lines = terrain.grid_lines(r, (0.0, 0.0), 30.0, spacing_m=10.0, lift_m=0.05)
    points = lines.reshape(-1, 3)
    np.testing.assert_allclose(points[:, 2], points[:, :2] @ r + 0.05, atol=1e-9)
    # 7 east-west and 7 north-south lines at -30, -20, ..., 30.
    assert lines.shape == (14, 2, 3)


def test_fire_ring_is_a_circle_on_the_terrain_around_the_target():
    r = terrain.gradient(30.0, 60.0)
    target = np.array([12.0, -7.0])
    segments = terrain.ring(r, target, radius_m=5.0, segments=36, lift_m=0.0)
    points = segments.reshape(-1, 3)
    np.testing.assert_allclose(np.linalg.norm(points[:, :2] - target, axis=1), 5.0)
    np.testing.assert_allclose(points[:, 2], points[:, :2] @ r, atol=1e-9)
    # Closed: the last segment ends where the first starts.
    np.testing.assert_allclose(segments[-1, 1], segments[0, 0], atol=1e-9)


def test_compass_labels_point_to_their_bearings():
    r = terrain.gradient(25.0, 90.0)
    labels = dict(terrain.compass_labels(r, (0.0, 0.0), radius_m=40.0, lift_m=1.0))
    assert set(labels) == {"N", "E", "S", "W"}
    np.testing.assert_allclose(labels["N"][:2], [0.0, 40.0], atol=1e-9)
    np.testing.assert_allclose(labels["E"][:2], [40.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(labels["S"][:2], [0.0, -40.0], atol=1e-9)
    np.testing.assert_allclose(labels["W"][:2], [-40.0, 0.0], atol=1e-9)
    # East is uphill here: E sits grade/100 * 40 m above the plane's origin, W as far below.
    assert labels["E"][2] == pytest.approx(0.25 * 40.0 + 1.0)
    assert labels["W"][2] == pytest.approx(-0.25 * 40.0 + 1.0)


def test_uphill_arrow_points_uphill_and_is_absent_on_flat_ground():
    assert terrain.uphill_arrow(terrain.gradient(0.0, 45.0), (0.0, 0.0), 10.0) is None
    r = terrain.gradient(50.0, 135.0)
    start, end = terrain.uphill_arrow(r, (0.0, 0.0), 10.0, lift_m=0.0)
    b = math.radians(135.0)
    np.testing.assert_allclose((end - start)[:2], 10.0 * np.array([math.sin(b), math.cos(b)]))
    assert end[2] > start[2]


def test_a_pointer_ray_through_a_terrain_point_picks_that_point():
    r = terrain.gradient(45.0, 300.0)
    point = np.array([8.0, -13.0, float(terrain.height(r, [8.0, -13.0]))])
    camera = np.array([-40.0, -60.0, 50.0])
    direction = (point - camera) / np.linalg.norm(point - camera)
    hit = terrain.intersect_ray(r, camera, direction)
    np.testing.assert_allclose(hit, point, atol=1e-9)
    # Looking away from the terrain, or along it, picks nothing.
    assert terrain.intersect_ray(r, camera, -direction) is None
    flat = terrain.gradient(0.0, 0.0)
    assert terrain.intersect_ray(flat, [0.0, 0.0, 10.0], [1.0, 0.0, 0.0]) is None


def test_contours_lie_at_equal_heights_inside_the_patch():
    r = terrain.gradient(30.0, 45.0)
    interval = terrain.contour_interval(30.0)
    assert interval is not None and interval / 0.3 >= terrain.MIN_CONTOUR_SPACING_M
    lines = terrain.contour_lines(r, [10.0, 0.0], 60.0, interval)
    assert lines
    for z, ends in lines:
        assert z / interval == pytest.approx(round(z / interval))
        np.testing.assert_allclose(terrain.height(r, ends[:, :2]), z, atol=1e-9)
        assert np.all(np.abs(ends[:, :2] - [10.0, 0.0]) <= 60.0 + 1e-9)
    assert terrain.contour_interval(0.0) is None


def test_grid_labels_name_the_lines_every_20_m():
    labels = terrain.grid_labels([0.0, 0.0], 60.0, terrain.gradient(0.0, 0.0))
    texts = [text for text, _ in labels]
    assert "E 20" in texts and "N -40" in texts and "E 10" not in texts
