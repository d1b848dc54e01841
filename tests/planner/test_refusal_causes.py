"""Each refusal names the requested option that caused it, and what would help.

An operator who ticks a safety option and is told to reduce the wind changes the
wrong input. Each case below plans without the option first (it plans), then with
it: the refusal must name the option as the request spells it, never the input
that flew a moment ago.
"""

from __future__ import annotations

import pytest

from planner import Planner, ScenarioError

# A tailwind the loaded vehicle can just hold the start in at full usable thrust (it needs
# 40.2 N of its 40.8), but not with the risk bound's first thrust reserve (3 %: 39.6 N).
STRONG_TAILWIND = {
    "payload": {"mass_kg": 0.85},
    "constraints": {"heading_deg": 0.0},
    "environment": {"wind": {"speed_mps": 8.8, "from_bearing_deg": 180.0}},
    "risk": {"samples": 0},
    "conventional": {"enabled": False},
}
BOUND = {"max_ground_contact_probability": 1e-3}


def test_a_risk_bound_that_cannot_be_met_names_the_bound_not_the_wind(planner: Planner):
    plain = planner.plan(STRONG_TAILWIND, max_wall_s=20.0)
    assert plain.status == "optimal", plain.reason
    bounded = planner.plan({**STRONG_TAILWIND, "safety": BOUND}, max_wall_s=20.0)
    assert bounded.status == "infeasible"
    reason = bounded.reason
    assert reason.startswith("the risk bound (safety.max_ground_contact_probability = 0.001")
    assert "environment.wind" not in reason and "reduce the wind" not in reason
    # The rounds it flew, why the next one was not planned, and the bound that would be met.
    reached = bounded.safety["reached"]
    assert bounded.safety["rounds"] and reached > 1e-3
    assert "thrust reserve of 3%" in reason
    assert f"A bound of {reached:.2g} or more" in reason
    assert "without the bound the drop plans" in reason


def test_a_wind_no_heading_can_fly_names_the_wind():
    too_windy = {**STRONG_TAILWIND, "environment": {"wind": {"speed_mps": 15.0}}}
    too_windy["constraints"] = {}
    with pytest.raises(ScenarioError) as refused:
        Planner(helper=False).plan(too_windy)
    assert refused.value.loc == "environment.wind.speed_mps"
    assert "no allowed heading can be flown" in refused.value.message
    assert "wait for less wind" in refused.value.message or "reduce the wind" in (
        refused.value.message
    )
