"""The payload's fall: the ideal point against the closed form, drag against physics."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.model.ballistics import landing_along_plane
from planner.model.constants import GRAVITY_MPS2
from planner.risk.figures import moments
from planner.sim.payload_flight import Release, drag_landing, ideal_landing


def _release(n, px=0.0, vx=0.0, pz=10.0, vz=0.0, py=0.0, vy=0.0):
    full = [
        np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy() for v in (px, vx, pz, vz, py, vy)
    ]
    return Release(*full)


@settings(max_examples=25)
@given(
    st.floats(2.0, 40.0),
    st.floats(0.0, 15.0),
    st.floats(0.05, 2.0),
    st.integers(0, 2**31 - 1),
)
def test_gaussian_release_velocity_error_gives_the_known_landing_sigma(height, speed, sigma, seed):
    # Level ground, released level: t_ff = sqrt(2 h / g) whatever v_x, so the landing
    # is linear in v_x and its sigma is sigma_v t_ff, along and across alike.
    rng = np.random.default_rng(seed)
    n = 20_000
    vx = speed + sigma * rng.standard_normal(n)
    vy = sigma * rng.standard_normal(n)
    landing = ideal_landing(_release(n, px=-5.0, vx=vx, pz=height, vy=vy), 0.0, 0.0)
    t_ff = math.sqrt(2.0 * height / GRAVITY_MPS2)
    expected = sigma * t_ff
    # The sample std of 20 000 normals is within 2 % of sigma at 5 standard errors.
    assert math.isclose(moments(landing.along)["std"], expected, rel_tol=0.025)
    assert math.isclose(moments(landing.across)["std"], expected, rel_tol=0.025)
    assert math.isclose(
        moments(landing.along)["mean"],
        -5.0 + speed * t_ff,
        abs_tol=4 * expected / math.sqrt(n) + 1e-9,
    )


@given(
    st.floats(-20, 0), st.floats(0, 15), st.floats(3, 30), st.floats(-6, 3), st.floats(-0.5, 0.5)
)
def test_ideal_landing_is_the_planners_ballistics(px, vx, pz, vz, rise):
    ours = ideal_landing(_release(1, px, vx, pz, vz), rise, 0.0).along[0]
    theirs = landing_along_plane(px, vx, pz, vz, rise)
    assert math.isclose(ours, theirs, rel_tol=1e-12, abs_tol=1e-9)


def test_drag_with_a_huge_ballistic_coefficient_is_ideal():
    release = _release(3, px=-8.0, vx=np.array([9.0, 11.5, 13.0]), pz=6.0, vz=-5.0, vy=0.5)
    ideal = ideal_landing(release, 0.1, -0.05)
    dragged = drag_landing(release, np.zeros((3, 3)), 1e9, 1.225, 0.1, -0.05)
    assert np.allclose(dragged.along, ideal.along, atol=1e-3)
    assert np.allclose(dragged.across, ideal.across, atol=1e-3)
    assert np.allclose(dragged.fall_time, ideal.fall_time, atol=1e-3)


def test_drag_lands_short_and_drifts_with_the_wind():
    release = _release(2, px=-8.0, vx=11.5, pz=6.0, vz=-5.0)
    ideal = ideal_landing(release, 0.0, 0.0)
    still = drag_landing(release, np.zeros((3, 2)), 20.0, 1.225, 0.0, 0.0)
    assert (still.along < ideal.along - 0.05).all()
    crosswind = np.array([[0.0, 0.0], [3.0, -3.0], [0.0, 0.0]])
    windy = drag_landing(release, crosswind, 20.0, 1.225, 0.0, 0.0)
    assert windy.across[0] > 0.01 and windy.across[1] < -0.01
