"""The plans kept on screen (viewer.session.history)."""

import pytest
from made_up_plans import make_plan

import schemas
from viewer.session.history import PlanHistory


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


def test_labels_name_what_differs_from_the_plan_before_and_find_the_plan():
    history = PlanHistory()
    a, _ = history.add(make_plan(plan_id="a", heading_deg=30.0), make_plan().request)
    pump = make_plan(plan_id="b", heading_deg=200.0, release_model="pump")
    windy = pump.request.model_copy(
        update={
            "environment": schemas.Environment(
                wind=schemas.Wind(speed_mps=6.0, from_bearing_deg=270.0)
            )
        }
    )
    b, _ = history.add(pump.model_copy(update={"request": windy}), windy)
    wind, slope = a.sent.environment.wind, a.sent.environment.terrain.grade_percent
    assert a.label == (
        f"#1 immediate, 0.85 kg, wind {wind.speed_mps:g} m/s from {wind.from_bearing_deg:g}°, "
        f"slope {slope:g} %"
    )
    # Another release model and wind, and the pump plan's own heading and slope.
    assert b.label.startswith("#2 pump release, wind 6 m/s from 270°")
    again, _ = history.add(pump.model_copy(update={"request": windy}), windy)
    assert again.label == "#3 same inputs"
    assert history.by_label(b.label) is b
    assert history.by_label("nothing") is None
    assert a.key != b.key and "/" not in a.key


def test_a_named_plan_is_listed_by_its_name():
    history = PlanHistory()
    plan = make_plan()
    named = plan.request.model_copy(update={"name": "ridge east"})
    kept, _ = history.add(plan.model_copy(update={"request": named}), named)
    assert kept.label.startswith("#1 ridge east: immediate, ")
    # The name as sent, also when the service's echo of the request drops it.
    echoed, _ = history.add(plan, named)
    assert echoed.label == "#2 ridge east: same inputs"


@pytest.mark.parametrize("capacity", [0, -1])
def test_history_needs_room_for_one_plan(capacity):
    with pytest.raises(ValueError):
        PlanHistory(capacity)
