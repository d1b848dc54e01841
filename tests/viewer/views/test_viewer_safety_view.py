"""viewer.views.safety: the /safety nodes of the inspected plan and the Safety folder's toggles."""

from __future__ import annotations

import numpy as np
from safe_plans import with_safety

from viewer.views.safety import ROOT, SafetyView


def node(server, name):
    return server.scene.get_handle_by_name(name)


def test_a_failsafe_plan_draws_its_branch_plume_and_ghost(viser_server, plan):
    view = SafetyView(viser_server)
    view.show(with_safety(plan, survives=True), np.array([5.0, 6.0, 0.0]))
    for name in (
        "failsafe",
        "failsafe_beads",
        "failsafe_lowest",
        "failsafe_label",
        "zone/plume",
        "zone/rim_foot",
        "zone/rim_top",
        "conventional/ghost",
        "conventional/release",
        "conventional/label",
    ):
        assert node(viser_server, f"{ROOT}/{name}") is not None, name
    assert tuple(node(viser_server, ROOT).position) == (5.0, 6.0, 0.0)
    label = node(viser_server, f"{ROOT}/failsafe_label")
    assert label.text.startswith("stuck payload: survives")


def test_a_crashing_branch_says_so_in_the_scene(viser_server, plan):
    view = SafetyView(viser_server)
    view.show(with_safety(plan, survives=False), np.zeros(3))
    assert "crashes" in node(viser_server, f"{ROOT}/failsafe_label").text


def test_the_toggles_hide_the_ghost_and_the_plume(viser_server, plan):
    view = SafetyView(viser_server)
    view.show(with_safety(plan), np.zeros(3))
    view.show_conventional.value = False
    view.show_plume.value = False
    assert not node(viser_server, f"{ROOT}/conventional").visible
    assert not node(viser_server, f"{ROOT}/zone").visible
    view.show(with_safety(plan), np.zeros(3))  # a new plan keeps the operator's choice
    assert not node(viser_server, f"{ROOT}/conventional").visible
    view.show_conventional.value = True
    assert node(viser_server, f"{ROOT}/conventional").visible


def test_a_plain_plan_draws_no_branch_and_a_new_plan_clears_the_old_one(viser_server, plan):
    view = SafetyView(viser_server)
    view.show(with_safety(plan), np.zeros(3))
    view.show(plan, np.zeros(3))
    assert node(viser_server, f"{ROOT}/failsafe") is None
    assert node(viser_server, f"{ROOT}/conventional/ghost") is None
