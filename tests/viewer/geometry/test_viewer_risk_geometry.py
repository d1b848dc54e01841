"""viewer.geometry.risk: the landing ellipses, the clearance band, the sampled flights."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from made_up_plans import make_plan
from risky_plans import flight, loop, with_risk

from viewer.geometry import manoeuvre, risk, terrain


@settings(max_examples=25, deadline=None)
@given(
    st.floats(0.0, 359.9),
    st.floats(-3.0, 3.0),
    st.floats(-3.0, 3.0),
    st.floats(0.05, 4.0),
    st.floats(0.05, 4.0),
)
def test_each_ellipse_is_k_sigma_about_the_mean_along_and_across_the_heading(
    heading, mean_along, mean_across, std_along, std_across
):
    plan = with_risk(
        make_plan(heading_deg=heading),
        loop(along=(mean_along, std_along), across=(mean_across, std_across)),
    )
    along, across = risk.track_axes(heading)
    centre = mean_along * along + mean_across * across
    ellipses = risk.landing_ellipses(plan)
    assert [e.label for e in ellipses] == ["50 %", "90 %"]
    r = manoeuvre.plan_gradient(plan)
    for e in ellipses:
        k = risk.ellipse_scale(e.share)
        d = e.points_m[:, :2] - centre
        radius = (d @ along / (k * std_along)) ** 2 + (d @ across / (k * std_across)) ** 2
        assert radius == pytest.approx(np.ones(len(d)), abs=1e-9)
        assert e.points_m[:, 2] == pytest.approx(terrain.height(r, e.points_m[:, :2]) + risk.LIFT_M)


@pytest.mark.parametrize("share", [0.5, 0.9])
def test_the_ellipse_holds_its_share_of_gaussian_landings(share):
    rng = np.random.default_rng(3)
    points = rng.standard_normal((200_000, 2)) * [1.7, 0.6]
    k = risk.ellipse_scale(share)
    inside = ((points[:, 0] / (k * 1.7)) ** 2 + (points[:, 1] / (k * 0.6)) ** 2) <= 1.0
    assert inside.mean() == pytest.approx(share, abs=0.005)


def test_the_heading_axes_follow_the_compass():
    along, across = risk.track_axes(90.0)  # east: the left is north
    assert along == pytest.approx([1.0, 0.0]) and across == pytest.approx([0.0, 1.0])


def test_no_risk_no_geometry(plan):
    assert risk.landing_ellipses(plan) == []
    assert risk.clearance_band(plan) is None
    assert risk.sample_flight_paths(plan) == []
    assert risk.sample_landings(plan).shape == (0, 3)


@given(st.floats(-2.0, 2.9))
def test_the_band_hangs_below_the_path_by_the_clearance_the_worst_5_percent_lose(p05):
    plan = with_risk(make_plan(), loop(p05=p05))
    vertices, faces = risk.clearance_band(plan)
    n = len(plan.trajectory)
    top, bottom = vertices[:n], vertices[n:]
    drop = plan.verification.min_clearance_m - p05
    assert risk.clearance_drop_m(plan) == pytest.approx(max(drop, 0.0))
    assert top == pytest.approx(np.array([s.position_m for s in plan.trajectory]))
    assert (top - bottom)[:, 2] == pytest.approx(np.full(n, max(drop, 0.05)))
    assert faces.shape == (2 * (n - 1), 3) and faces.max() == 2 * n - 1
    assert risk.band_reaches_terrain(plan) == (p05 < 0.0)


def test_sampled_flights_are_the_plans_own(plan):
    flights = [flight(plan, shift) for shift in (-1.0, 0.5, 2.0)]
    risky = with_risk(plan, flights=flights)
    paths = risk.sample_flight_paths(risky)
    assert [p.tolist() for p in paths] == [f["path_m"] for f in flights]
    landings = risk.sample_landings(risky)
    assert landings[:, 0].tolist() == [-1.0, 0.5, 2.0]
    assert math.isclose(landings[0, 1], 0.5)
