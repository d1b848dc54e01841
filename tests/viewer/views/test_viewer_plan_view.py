"""viewer.views.plans: the nodes a kept plan puts in the scene, inspected or not."""

from __future__ import annotations

import numpy as np

from viewer.geometry import manoeuvre
from viewer.session.history import PlanHistory
from viewer.views.plans import LABELLED_MARKERS, PlanView, markers


def keep(plan):
    history = PlanHistory()
    kept, _ = history.add(plan, plan.request)
    return kept


def node(server, name):
    return server.scene.get_handle_by_name(name)


def test_markers_name_every_point_of_the_geometry(plan):
    geometry = manoeuvre.plan_geometry(plan)
    found = markers(geometry)
    assert found["entry"][0] is geometry.entry
    assert found["centroid"][0] is geometry.footprint_centroid
    assert LABELLED_MARKERS <= found.keys()


def test_the_inspected_plan_has_every_marker_and_label(viser_server, plan):
    kept = keep(plan)
    PlanView(viser_server).draw(kept, emphasised=True, target=np.zeros(3))
    root = f"/plans/{kept.key}"
    for name in (
        "path",
        "heading",
        "entry",
        "release",
        "impact",
        "min_clearance",
        "clearance_line",
        "payload_arc",
        "release_failure",
        "entry_label",
        "release_label",
    ):
        assert node(viser_server, f"{root}/{name}") is not None, name


def test_another_plan_keeps_only_its_path_release_and_impact(viser_server, plan):
    kept = keep(plan)
    PlanView(viser_server).draw(kept, emphasised=False, target=np.zeros(3))
    root = f"/plans/{kept.key}"
    for name in ("path", "release", "impact", "payload_arc"):
        assert node(viser_server, f"{root}/{name}") is not None, name
    for name in ("heading", "entry", "min_clearance", "clearance_line", "release_label"):
        assert node(viser_server, f"{root}/{name}") is None, name


def test_a_plan_is_drawn_kept_only_when_chosen_moved_and_removed(viser_server, plan):
    from viewer.session.history import PlanHistory

    history = PlanHistory()
    kept, _ = history.add(plan, plan.request)
    other, _ = history.add(plan, plan.request)
    view = PlanView(viser_server)
    view.draw(kept, emphasised=True, target=np.zeros(3))
    view.draw(other, emphasised=False, target=np.zeros(3))
    view.keep_only([kept])
    assert view.drawn() == {f"/plans/{kept.key}"} and node(viser_server, "/plans/plan2") is None
    view.move_to([kept], np.array([3.0, 4.0, 1.0]))
    np.testing.assert_allclose(node(viser_server, f"/plans/{kept.key}").position, [3.0, 4.0, 1.0])
    view.remove(kept)
    assert node(viser_server, f"/plans/{kept.key}") is None


def test_kept_plans_have_their_own_colour_and_a_b_tags(viser_server, plan):
    from viewer.session.history import PlanHistory
    from viewer.views.plans import PlanView, plan_color

    history = PlanHistory()
    first, _ = history.add(plan, plan.request)
    second, _ = history.add(plan, plan.request)
    assert plan_color(first) != plan_color(second)
    view = PlanView(viser_server)
    view.draw(first, emphasised=False, target=np.zeros(3), tag="A")
    tag = viser_server.scene.get_handle_by_name(f"/plans/{first.key}/tag")
    assert tag is not None and tag.text == "A: #1"
