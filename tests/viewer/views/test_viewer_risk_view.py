"""viewer.views.risk: the Risk folder, the summary's risk box and the /risk nodes."""

from __future__ import annotations

import numpy as np
from made_up_plans import make_plan
from risky_plans import flight, loop, with_risk

from viewer.views.risk import ROOT, RiskView


def _view(server):
    return RiskView(server, server.gui.add_html(""))


def node(server, name):
    return server.scene.get_handle_by_name(name)


def test_a_risky_plan_has_its_ellipses_band_and_hidden_samples(viser_server, plan):
    view = _view(viser_server)
    risky = with_risk(plan, loop(contact=0.02), flights=[flight(plan, 1.0), flight(plan, -1.0)])
    view.show(risky, np.array([5.0, 6.0, 0.0]))
    for name in (
        "landing_50",
        "landing_90",
        "clearance_band",
        "samples/flight0",
        "samples/flight1",
        "samples/landings",
    ):
        assert node(viser_server, f"{ROOT}/{name}") is not None, name
    assert not node(viser_server, f"{ROOT}/samples").visible
    assert tuple(node(viser_server, ROOT).position) == (5.0, 6.0, 0.0)
    assert "data-warn='true'" in view.box.content


def test_the_toggle_shows_the_samples_and_the_threshold_rewrites_the_box(viser_server, plan):
    view = _view(viser_server)
    view.show(with_risk(plan, loop(contact=0.02), flights=[flight(plan, 1.0)]), np.zeros(3))
    view.show_samples.value = True
    assert node(viser_server, f"{ROOT}/samples").visible
    view.threshold.value = 0.05
    assert "data-warn='false'" in view.box.content


def test_a_plan_without_risk_draws_nothing_and_says_so(viser_server):
    view = _view(viser_server)
    view.show(make_plan(), np.zeros(3))
    assert node(viser_server, f"{ROOT}/landing_50") is None
    assert "not assessed" in view.box.content


def test_the_risk_follows_the_target(viser_server, plan):
    view = _view(viser_server)
    view.show(with_risk(plan), np.zeros(3))
    view.move_to(np.array([1.0, 2.0, 3.0]))
    assert tuple(node(viser_server, ROOT).position) == (1.0, 2.0, 3.0)
