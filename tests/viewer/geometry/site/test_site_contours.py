"""Marching squares against surfaces whose contours are known: a cone's circles, a
saddle's crossing lines."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from viewer.geometry.site.contours import contour_interval, contour_levels, contour_segments
from viewer.geometry.site.ground import Ground


def grid(f, half: float = 100.0, step: float = 2.0) -> Ground:
    ticks = np.arange(-half, half + step / 2, step)
    e, n = np.meshgrid(ticks, ticks, indexing="ij")
    return Ground(ticks, ticks, f(e, n))


@settings(max_examples=12, deadline=None)
@given(st.floats(20.0, 80.0), st.floats(-7.0, 7.0), st.floats(-7.0, 7.0))
def test_a_cones_contours_are_circles_of_the_radius_its_slope_gives(radius, cx, cy):
    # h = 50 - 0.5 r: the contour at level c is the circle r = (50 - c) / 0.5.
    ground = grid(lambda e, n: 50.0 - 0.5 * np.hypot(e - cx, n - cy))
    level = 50.0 - 0.5 * radius
    segments = contour_segments(ground, level, lift_m=0.25)
    ends = segments[..., :2].reshape(-1, 2) - [cx, cy]
    # Linear interpolation along a cell edge meets the cone within a fraction of a cell.
    assert np.allclose(np.hypot(ends[:, 0], ends[:, 1]), radius, atol=0.05)
    length = np.linalg.norm(segments[:, 1] - segments[:, 0], axis=1).sum()
    assert length == pytest.approx(2 * math.pi * radius, rel=0.01)
    assert np.allclose(segments[..., 2], level + 0.25)


def test_a_saddles_contour_lies_on_its_hyperbola_and_the_centre_joins_the_saddle_cell():
    # h = (e + 1)(n + 1) is linear along every cell edge, so each crossing is exact: the
    # contour h = -0.5 is the hyperbola through the SE and NW quadrants about (-1, -1).
    ground = grid(lambda e, n: (e + 1.0) * (n + 1.0), half=20.0)
    segments = contour_segments(ground, -0.5)
    ends = segments[..., :2].reshape(-1, 2)
    assert np.allclose((ends[:, 0] + 1.0) * (ends[:, 1] + 1.0), -0.5)
    # The saddle cell (-2..0)^2: corners 1, -1, 1, -1 about -0.5, centre 0 above it, on the
    # SW corner's side: its two segments cut off the SE and NW corners, one in each.
    inside = np.all((segments[..., :2] >= -2.0) & (segments[..., :2] <= 0.0), axis=(1, 2))
    saddle = segments[inside][..., :2] + 1.0
    assert len(saddle) == 2
    quadrants = sorted(tuple(np.sign(seg.mean(axis=0)).astype(int)) for seg in saddle)
    assert quadrants == [(-1, 1), (1, -1)]


def test_voids_give_no_contour_and_levels_are_round_multiples():
    ground = grid(lambda e, n: 0.3 * e, half=10.0)
    heights = ground.heights_m.copy()
    heights[:, :] = np.nan
    assert len(contour_segments(Ground(ground.east_m, ground.north_m, heights), 0.0)) == 0
    assert list(contour_levels(ground, 1.0)) == list(np.arange(-3.0, 4.0))
    assert contour_interval(relief_m=300.0) == 25.0
    assert contour_interval(relief_m=8.0) == 1.0
