"""The wind arrow (viewer.geometry.wind): velocity -speed (sin b, cos b) for the from-bearing b."""

import math

import numpy as np
import pytest

from viewer.geometry import terrain, wind


@pytest.mark.parametrize("from_bearing", [0.0, 90.0, 135.0, 180.0, 270.0, 359.0])
def test_wind_velocity_blows_away_from_its_from_bearing(from_bearing):
    r = terrain.gradient(30.0, 45.0)
    b = math.radians(from_bearing)
    expected_xy = -4.0 * np.array([math.sin(b), math.cos(b)])
    velocity = wind.wind_velocity(4.0, from_bearing, r)
    np.testing.assert_allclose(velocity[:2], expected_xy, atol=1e-12)
    # Parallel to the terrain: the vertical part is r . w_xy.
    assert velocity[2] == pytest.approx(float(r @ expected_xy))


def test_a_north_wind_blows_south():
    velocity = wind.wind_velocity(5.0, 0.0, terrain.gradient(0.0, 0.0))
    np.testing.assert_allclose(velocity, [0.0, -5.0, 0.0], atol=1e-12)


def test_the_arrow_points_downwind_is_scaled_and_ends_upwind_of_the_target():
    r = terrain.gradient(20.0, 10.0)
    target = np.array([5.0, 5.0])
    start, end = wind.wind_arrow(3.0, 135.0, r, target, metres_per_mps=2.0, standoff_m=6.0)
    b = math.radians(135.0)
    downwind = -np.array([math.sin(b), math.cos(b)])
    along = end - start
    assert np.linalg.norm(along) == pytest.approx(
        2.0 * np.linalg.norm(wind.wind_velocity(3, 135, r))
    )
    horizontal = along[:2] / np.linalg.norm(along[:2])
    np.testing.assert_allclose(horizontal, downwind, atol=1e-12)
    # The head stops short of the target, on the upwind side.
    assert float((target - end[:2]) @ downwind) > 0.0


def test_calm_air_has_no_arrow():
    assert wind.wind_arrow(0.0, 90.0, terrain.gradient(0, 0), (0.0, 0.0)) is None
