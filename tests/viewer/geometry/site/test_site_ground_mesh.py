"""The DEM's ground grid, its mesh and its hillshade, against planes worked by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from viewer.geometry.site.ground import Ground, decimated, intersect_ray
from viewer.geometry.site.mesh import hillshade, mesh_of, vertex_colors


def plane(gx: float, gy: float, n: int = 21, step: float = 5.0) -> Ground:
    east = np.arange(n) * step - (n - 1) * step / 2
    north = np.arange(n) * step - (n - 1) * step / 2
    e, nn = np.meshgrid(east, north, indexing="ij")
    return Ground(east, north, gx * e + gy * nn)


@settings(max_examples=30, deadline=None)
@given(
    st.floats(-1.0, 1.0),
    st.floats(-1.0, 1.0),
    st.floats(-49.0, 49.0),
    st.floats(-49.0, 49.0),
)
def test_bilinear_heights_are_exact_on_a_plane(gx, gy, e, n):
    ground = plane(gx, gy)
    assert float(ground.height(e, n)) == pytest.approx(gx * e + gy * n, abs=1e-9)


def test_off_the_grid_is_nan_and_a_bad_shape_is_refused():
    ground = plane(0.1, 0.0)
    assert np.isnan(ground.height(51.0, 0.0)) and np.isnan(ground.height(0.0, -50.1))
    with pytest.raises(ValueError, match="east x north"):
        Ground(np.arange(3.0), np.arange(4.0), np.zeros((4, 3)))


@pytest.mark.parametrize("budget", [50, 100, 441, 1000])
def test_decimation_keeps_within_the_vertex_budget_and_the_regular_grid(budget):
    ground = plane(0.2, -0.1)
    small = decimated(ground, budget)
    assert small.heights_m.size <= budget
    steps = np.diff(small.east_m)
    assert np.allclose(steps, steps[0])
    # Still the same ground where it has nodes.
    e, n = np.meshgrid(small.east_m, small.north_m, indexing="ij")
    assert np.allclose(small.heights_m, 0.2 * e - 0.1 * n)
    if budget >= 441:
        assert small is ground


def test_a_ray_meets_the_ground_where_the_plane_says():
    ground = plane(0.3, 0.0)
    origin = np.array([-40.0, -40.0, 80.0])
    target = np.array([10.0, 5.0, 3.0])  # on the plane: 0.3 * 10
    hit = intersect_ray(ground, origin, target - origin)
    assert hit is not None and np.allclose(hit, target, atol=1e-6)
    assert intersect_ray(ground, origin, [0.0, 0.0, 1.0]) is None  # the sky


def test_mesh_faces_are_counter_clockwise_from_above_and_skip_voids():
    ground = plane(0.0, 0.0, n=5)
    heights = ground.heights_m.copy()
    heights[2, 2] = np.nan
    vertices, faces = mesh_of(Ground(ground.east_m, ground.north_m, heights))
    a, b, c = (vertices[faces[:, k], :2] for k in range(3))
    cross = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]
    assert (cross > 0).all()
    # 4 x 4 cells, 2 triangles each, less the 6 that share the void's vertex (both of the
    # cells to its SW and NE, one of those to its SE and NW: the diagonals run SW-NE).
    assert len(faces) == 2 * 16 - 6
    assert np.isfinite(vertices).all()


def test_hillshade_lights_a_north_west_face_fully_and_a_south_east_one_not_at_all():
    # Level ground: sin(45 deg). A 45 deg face turned to the NW sun at 45 deg: its normal is
    # the light. The same face turned SE: the light grazes at 90 deg.
    assert np.allclose(hillshade(plane(0.0, 0.0)), math.sin(math.radians(45.0)))
    rise = 1.0 / math.sqrt(2.0)  # a 45 deg slope rising to the SE: the face looks NW
    assert np.allclose(hillshade(plane(rise, -rise)), 1.0)
    assert np.allclose(hillshade(plane(-rise, rise)), 0.0, atol=1e-12)
    colours = vertex_colors(plane(-rise, rise), base=(200, 100, 50))
    assert colours.shape == (21 * 21, 3) and (colours[0] == [70, 35, 17]).all()
