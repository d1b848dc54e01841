"""The payload bisection of a failsafe plan that does not survive (no solver: a rule
stands in for "a plan was found", so the bisection's own arithmetic is what is tested)."""

from __future__ import annotations

import math

from hypothesis import given
from hypothesis import strategies as st

from planner.model.scenario import Scenario
from planner.safety.failsafe_limit import LIGHTEST_SHARE, LIMIT_PLANS, largest_payload

REQUESTED_KG = 0.95
SCENARIO = Scenario.from_dict({"payload": {"mass_kg": REQUESTED_KG}})
LIGHT_KG = LIGHTEST_SHARE * REQUESTED_KG
RESOLUTION_KG = (REQUESTED_KG - LIGHT_KG) / 2 ** (LIMIT_PLANS - 1)
"""What five halvings of the range leave: the bracket around the true limit."""


def bracket(survives_up_to: float, too_light: float = 0.0):
    tried: list[float] = []

    def survives(lighter: Scenario, _deadline: float) -> bool:
        tried.append(lighter.payload.mass_kg)
        return too_light < lighter.payload.mass_kg <= survives_up_to

    return largest_payload(SCENARIO, survives, budget_s=1e6), tried


@given(st.floats(LIGHT_KG, REQUESTED_KG, exclude_max=True))
def test_the_limit_is_bracketed_to_the_bisections_resolution(limit_kg):
    found, tried = bracket(limit_kg)
    assert found.largest_kg is not None
    assert found.largest_kg <= limit_kg < found.failed_kg
    assert found.failed_kg - found.largest_kg <= RESOLUTION_KG * (1 + 1e-9)
    assert found.plans == len(tried) <= LIMIT_PLANS
    # Reported rounded down to the gram, so the printed payload plans too.
    printed = float(found.words().split("exists is ")[1].split(" kg")[0])
    assert printed <= limit_kg and math.isclose(printed, found.largest_kg, abs_tol=1e-3)


@given(st.floats(0.0, LIGHT_KG, exclude_max=True))
def test_below_the_light_end_no_payload_plans(limit_kg):
    found, tried = bracket(limit_kg)
    assert found.largest_kg is None and not found.out_of_time
    assert tried[-1] == LIGHT_KG and len(tried) == LIMIT_PLANS
    assert "not even" in found.words()


@given(st.floats(0.3, REQUESTED_KG, exclude_max=True))
def test_a_light_end_that_does_not_plan_hides_no_heavier_payload_that_does(limit_kg):
    # A light payload leaves the pull-out little mass to lose: its plan can fail where a
    # heavier one plans (0.095 kg into 8 m/s of headwind on the compiled solvers).
    found, tried = bracket(limit_kg, too_light=LIGHT_KG)
    assert found.largest_kg is not None and found.largest_kg <= limit_kg < found.failed_kg
    assert LIGHT_KG not in tried
