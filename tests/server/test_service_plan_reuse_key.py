"""The request key (server/request_key.py): one key per drop, whatever way it was written.

Pure: no server. Requests are validated as the service does
(``PlanRequest.model_validate``, then ``model_dump(mode="json")``) before
they are keyed.
"""

from __future__ import annotations

import json
import random
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from schemas import PlanRequest
from server import request_key as rk


def key_of(body: dict[str, Any]) -> str:
    return rk.request_key(PlanRequest.model_validate(body).model_dump(mode="json"))


def shuffled(value: Any, rng: random.Random) -> Any:
    """The same JSON with the keys of every object in another order."""
    if isinstance(value, dict):
        items = list(value.items())
        rng.shuffle(items)
        return {k: shuffled(v, rng) for k, v in items}
    if isinstance(value, list):
        return [shuffled(v, rng) for v in value]
    return value


@st.composite
def requests(draw: st.DrawFn) -> dict[str, Any]:
    """Valid requests over the fields a ground station sets most."""
    body: dict[str, Any] = {
        "payload": {
            "mass_kg": draw(st.floats(0.1, 1.5)),
            "release": {"model": draw(st.sampled_from(["immediate", "pump", "bucket"]))},
        },
        "environment": {
            "wind": {
                "speed_mps": draw(st.floats(0, 4)),
                "from_bearing_deg": draw(st.floats(0, 359)),
            },
            "terrain": {"grade_percent": draw(st.floats(0, 10)), "uphill_bearing_deg": 90.0},
        },
    }
    if draw(st.booleans()):
        body["start"] = {
            "distance_m": draw(st.floats(30, 60)),
            "altitude_m": draw(st.floats(20, 40)),
        }
    if draw(st.booleans()):
        body["risk"] = {
            "samples": draw(st.sampled_from([0, 200, 500])),
            "seed": draw(st.integers(0, 9)),
        }
    if draw(st.booleans()):
        body["name"] = draw(st.text(min_size=1, max_size=20))
    return body


@settings(max_examples=60, deadline=None)
@given(body=requests(), seed=st.integers(0, 2**16))
def test_field_order_and_spelled_out_defaults_give_the_same_key(body, seed):
    rng = random.Random(seed)
    key = key_of(body)
    assert key_of(shuffled(body, rng)) == key
    # Every default written out (what the validated request says), in another order.
    full = PlanRequest.model_validate(body).model_dump(mode="json")
    assert key_of(shuffled(full, rng)) == key
    # Integers where the schema has floats, as a hand-written request has them.
    if float(body["payload"]["mass_kg"]).is_integer():
        body = {**body, "payload": {**body["payload"], "mass_kg": int(body["payload"]["mass_kg"])}}
    assert key_of(json.loads(json.dumps(body))) == key


@settings(max_examples=60, deadline=None)
@given(body=requests(), name=st.text(min_size=1, max_size=30))
def test_the_operators_name_does_not_change_the_key(body, name):
    assert key_of({**body, "name": name}) == key_of({k: v for k, v in body.items() if k != "name"})


CHANGES = [
    ("payload", "mass_kg"),
    ("environment", "wind", "speed_mps"),
    ("environment", "wind", "from_bearing_deg"),
    ("environment", "terrain", "grade_percent"),
    ("start", "distance_m"),
    ("constraints", "min_clearance_m"),
    ("weights", "time"),
    ("vehicle", "drag_k_kg_per_m"),
    ("uncertainty", "drag_k_sigma"),
    ("risk", "seed"),
    ("fire_zone", "plume_height_m"),
]


@settings(max_examples=60, deadline=None)
@given(body=requests(), path=st.sampled_from(CHANGES), step=st.sampled_from([0.001, 0.05, 0.25]))
def test_changing_any_planning_value_changes_the_key(body, path, step):
    full = PlanRequest.model_validate(body).model_dump(mode="json")
    changed = json.loads(json.dumps(full))
    node = changed
    for part in path[:-1]:
        node = node[part]
    old = node[path[-1]]
    delta = 1 if isinstance(old, int) else step
    # Up, or down where up leaves the field's range: either way a valid other drop.
    for new in (old + delta, old - delta):
        node[path[-1]] = new
        try:
            PlanRequest.model_validate(changed)
        except ValidationError:
            continue
        break
    assert key_of(changed) != key_of(full)


def test_a_new_code_version_gives_new_keys(monkeypatch):
    body = {"payload": {"mass_kg": 0.85}}
    before = key_of(body)
    monkeypatch.setattr(rk, "code_version", lambda: "0.1.0+another-planner")
    assert key_of(body) != before


def test_the_code_version_hashes_the_planner_sources():
    version = rk.code_version()
    assert version.startswith("0.1.0+") and len(version.split("+")[1]) == 16
    assert any(True for _ in (rk.REPO / "planner").rglob("*.py"))


@pytest.mark.parametrize(
    ("status", "omitted", "wall_ms", "deadline_s", "reused"),
    [
        ("optimal", [], 900.0, 2.0, True),
        ("infeasible", [], 900.0, 2.0, False),
        ("solver_failed", [], 900.0, 2.0, False),
        ("optimal", [{"part": "risk", "reason": "not assessed"}], 900.0, 2.0, False),
        # Done after its deadline: the search may have been cut short by it.
        ("optimal", [], 2000.0, 2.0, False),
        ("optimal", [], 2600.0, 2.0, False),
    ],
)
def test_only_a_whole_optimal_plan_inside_its_deadline_gets_a_key(
    status, omitted, wall_ms, deadline_s, reused
):
    request = PlanRequest.model_validate({"payload": {"mass_kg": 0.85}}).model_dump(mode="json")
    key = rk.reuse_key(request, status, omitted, wall_ms, deadline_s)
    assert (key == rk.request_key(request)) if reused else key is None
