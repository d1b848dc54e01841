"""Dryden low-altitude turbulence: the specification's figures and the filters' variance."""

import math

import numpy as np
import pytest

from planner.sim.dryden import FT_M, gust_knots, low_altitude_scales


def test_at_1000_ft_the_low_altitude_form_is_isotropic():
    # 0.177 + 0.000823 * 1000 = 1: L_u = L_v = L_w = h and sigma_u = sigma_w there.
    s = low_altitude_scales(1000 * FT_M, 15.0)
    assert math.isclose(float(s.length_u_m), 1000 * FT_M, rel_tol=1e-9)
    assert math.isclose(float(s.length_w_m), 1000 * FT_M, rel_tol=1e-9)
    assert math.isclose(float(s.sigma_u_mps), float(s.sigma_w_mps), rel_tol=1e-9)
    assert math.isclose(float(s.sigma_w_mps), 1.5, rel_tol=1e-12)


def test_low_heights_are_taken_as_10_ft():
    low, floor = low_altitude_scales(0.5, 5.0), low_altitude_scales(10 * FT_M, 5.0)
    assert float(low.length_u_m) == pytest.approx(float(floor.length_u_m))


@pytest.mark.parametrize("speed, height", [(10.0, 3.0), (10.0, 12.0), (2.0, 25.0)])
def test_gusts_have_the_specified_sigma(speed, height):
    rng = np.random.default_rng(11)
    t = np.arange(0.0, 8.0, 0.1)
    n = 6000
    g = gust_knots(
        t,
        np.full(t.size, speed),
        np.full(t.size, height),
        4.0,
        rng.standard_normal((3, t.size, n)),
        rng.standard_normal((2, n)),
    )
    s = low_altitude_scales(height, 4.0)
    std = g.std(axis=2)  # across samples, at every knot: stationary from the start
    # u is exact; v and w hold their input over a knot (at most a few per cent).
    assert np.allclose(std[0], s.sigma_u_mps, rtol=0.06)
    assert np.allclose(std[1], s.sigma_u_mps, rtol=0.08)
    assert np.allclose(std[2], s.sigma_w_mps, rtol=0.10)


def test_no_wind_no_turbulence():
    t = np.arange(0.0, 1.0, 0.1)
    g = gust_knots(
        t, np.ones(t.size), np.ones(t.size), 0.0, np.ones((3, t.size, 4)), np.ones((2, 4))
    )
    assert not g.any()
