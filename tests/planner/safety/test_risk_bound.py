"""Risk-bounded plans (planner/safety/risk_bound.py): back-off until the closed loop meets p."""

from __future__ import annotations

from dataclasses import replace

import pytest
from hypothesis import given
from hypothesis import strategies as st

import schemas
from planner.model.scenario import Scenario
from planner.risk.figures import wilson_interval
from planner.risk.montecarlo import monte_carlo
from planner.risk.uncertainty import Uncertainty
from planner.safety import risk_bound
from planner.safety.risk_bound import Backoff, samples_for, upper_bound

PAPER = {"payload": {"mass_kg": 0.85}, "constraints": {"heading_deg": 0.0}, "risk": {"samples": 0}}
BOUND = 1e-3
CHECK_FLIGHTS = 4000


def _contacts(plan, seed: int) -> tuple[int, int]:
    """Ground contacts of an independent closed-loop Monte Carlo of ``plan`` as flown."""
    outcomes = monte_carlo(plan.manoeuvre, Uncertainty(), CHECK_FLIGHTS, seed)
    return int((outcomes.closed_loop.min_clearance < 0.0).sum()), CHECK_FLIGHTS


@given(st.floats(1e-4, 0.2), st.floats(0.5, 0.999))
def test_enough_flights_that_none_touching_proves_the_bound(bound, confidence):
    n = samples_for(bound, confidence)
    if n < risk_bound.MAX_SAMPLES:
        assert upper_bound(0, n, confidence) <= bound
    assert upper_bound(1, n, confidence) > upper_bound(0, n, confidence)


@given(st.floats(5e-324, 1e-6))
def test_a_vanishing_bound_asks_for_the_most_flights_not_an_overflow(bound):
    assert samples_for(bound, 0.999) == risk_bound.MAX_SAMPLES


def test_a_backoff_tightens_only_the_clearance_and_the_thrust():
    scenario = Scenario.from_dict(PAPER)
    tightened = Backoff(clearance_m=1.5, thrust_reserve=0.1).applied(scenario)
    assert tightened.constraints.min_clearance_m == pytest.approx(4.5)
    assert tightened.vehicle.usable_thrust_fraction == pytest.approx(0.72)
    assert (
        replace(tightened, constraints=scenario.constraints, vehicle=scenario.vehicle) == scenario
    )


def test_a_risk_bounded_plan_meets_its_bound_in_an_independent_monte_carlo(planner):
    bounded = planner.plan(
        {**PAPER, "safety": {"max_ground_contact_probability": BOUND}}, max_wall_s=30.0
    )
    assert bounded.status == "optimal", bounded.reason
    assert bounded.safety["met"] and len(bounded.safety["rounds"]) >= 2
    # The request is reported as asked; the plan kept more clearance than it asked.
    assert bounded.request["constraints"]["min_clearance_m"] == 3.0
    states, rise = bounded.manoeuvre.states, bounded.manoeuvre.plane.rise
    assert (states[:, 2] - rise * states[:, 0]).min() > 3.5
    plain = planner.plan(PAPER)
    # Another seed than the planner's rounds: the bound holds (not significantly above
    # it), where the plain plan, flown the same way, is significantly above it.
    events, trials = _contacts(bounded, seed=12345)
    assert wilson_interval(events, trials)[0] <= BOUND
    events, trials = _contacts(plain, seed=12345)
    assert wilson_interval(events, trials)[0] > BOUND
    assert bounded.manoeuvre.cost > plain.manoeuvre.cost  # safety has a price
    assert schemas.Plan.model_validate(bounded.to_dict()).safety.met


def test_a_bound_no_round_can_meet_is_infeasible_with_the_best_reached(planner, monkeypatch):
    monkeypatch.setattr(risk_bound, "MAX_ROUNDS", 1)  # no back-off allowed: round 0 only
    result = planner.plan({**PAPER, "safety": {"max_ground_contact_probability": BOUND}})
    assert result.status == "infeasible" and result.manoeuvre is None
    assert not result.safety["met"] and len(result.safety["rounds"]) == 1
    assert result.safety["reached"] > BOUND
    assert "lighter payload" in result.reason and f"{BOUND:g}" in result.reason
    plan = schemas.Plan.model_validate(result.to_dict())  # the contract carries the rounds
    assert plan.safety is not None and plan.safety.rounds[0].clearance_backoff_m == 0.0
    assert plan.status == "infeasible" and not plan.trajectory
