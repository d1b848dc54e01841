"""The plans kept on screen (viewer.history)."""

import pytest
from made_up_plans import make_plan

from viewer.history import PlanHistory


def test_keeps_the_last_few_and_drops_the_oldest():
    history = PlanHistory(capacity=3)
    dropped = []
    for k in range(5):
        plan = make_plan(plan_id=f"p{k}", heading_deg=10.0 * k)
        kept, evicted = history.add(plan, plan.request)
        dropped += evicted
        assert history.latest is kept
    assert [k.plan.id for k in history] == ["p2", "p3", "p4"]
    assert [k.plan.id for k in dropped] == ["p0", "p1"]
    assert len(history) == 3


def test_labels_name_the_heading_and_release_and_find_the_plan():
    history = PlanHistory()
    a, _ = history.add(make_plan(plan_id="a", heading_deg=30.0), make_plan().request)
    b, _ = history.add(
        make_plan(plan_id="b", heading_deg=200.0, release_model="pump"), make_plan().request
    )
    assert a.label == "#1 30.0° immediate"
    assert b.label == "#2 200.0° pump"
    assert history.by_label(b.label) is b
    assert history.by_label("nothing") is None
    assert a.key != b.key and "/" not in a.key


@pytest.mark.parametrize("capacity", [0, -1])
def test_history_needs_room_for_one_plan(capacity):
    with pytest.raises(ValueError):
        PlanHistory(capacity)
