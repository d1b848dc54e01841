"""Risk in the plan: the request's uncertainty and risk settings reach assess(), the plan
carries its figures (schemas.Plan), re-plans have none unless asked, sampled flights are
the Monte Carlo's own."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import schemas
from planner import ScenarioError
from planner.model.scenario import Scenario
from planner.risk import Uncertainty, assess, assess_scenario, monte_carlo

PAPER_REQUEST = {"payload": {"mass_kg": 0.85}, "constraints": {"heading_deg": 0.0}}

SCHEMA_FIELDS = schemas.Uncertainty.model_fields


def _bounds(name: str) -> tuple[float, float]:
    low = high = None
    for rule in SCHEMA_FIELDS[name].metadata:
        low = getattr(rule, "ge", low)
        high = getattr(rule, "le", high)
    assert low is not None and high is not None, name
    return low, high


def test_the_schema_mirrors_the_uncertainty_model_field_by_field():
    model = {f.name: f.default for f in dataclasses.fields(Uncertainty)}
    schema = {name: f.default for name, f in SCHEMA_FIELDS.items()}
    assert schema == model
    for name, f in SCHEMA_FIELDS.items():
        assert f.description and "(" in f.description, f"{name} says its unit"


@given(st.data())
def test_every_uncertainty_within_its_bounds_reaches_the_model(data):
    name = data.draw(st.sampled_from(sorted(SCHEMA_FIELDS)))
    low, high = _bounds(name)
    value = data.draw(st.floats(low, high))
    scenario = Scenario.from_dict({**PAPER_REQUEST, "uncertainty": {name: value}})
    assert getattr(Uncertainty.from_dict(scenario.uncertainty), name) == value


@given(st.data())
def test_an_uncertainty_beyond_its_bounds_is_refused_with_field_value_and_limit(data):
    name = data.draw(st.sampled_from(sorted(SCHEMA_FIELDS)))
    low, high = _bounds(name)
    above = data.draw(st.booleans())
    value = high * 1.5 + 1.0 if above else low - 1.0
    with pytest.raises(ScenarioError) as refused:
        Scenario.from_dict({**PAPER_REQUEST, "uncertainty": {name: value}})
    error = refused.value.errors[0]
    assert (error.loc, error.value, error.limit) == (
        f"uncertainty.{name}",
        value,
        high if above else low,
    )


@pytest.mark.parametrize(
    "risk, loc, limit",
    [
        ({"samples": schemas.MAX_RISK_SAMPLES + 1}, "risk.samples", schemas.MAX_RISK_SAMPLES),
        ({"samples": 1}, "risk.samples", 2),
        ({"samples": -3}, "risk.samples", 0),
        ({"samples": 10, "sample_flights": 11}, "risk.sample_flights", 10),
        ({"sample_flights": schemas.MAX_SAMPLE_FLIGHTS + 1}, "risk.sample_flights", 32),
        ({"seed": -1}, "risk.seed", 0),
    ],
)
def test_bad_risk_settings_name_the_field_and_the_limit(risk, loc, limit):
    with pytest.raises(ScenarioError) as refused:
        Scenario.from_dict({**PAPER_REQUEST, "risk": risk})
    assert (refused.value.loc, refused.value.limit) == (loc, limit)


def test_a_plan_carries_the_figures_of_its_requests_uncertainty_and_seed(planner):
    asked = {"drag_k_sigma": 0.2, "position_bias_m": 0.0}
    result = planner.plan(
        {**PAPER_REQUEST, "uncertainty": asked, "risk": {"samples": 60, "seed": 7}}
    )
    plan = result.to_dict()
    schemas.Plan.model_validate(plan)
    risk = dict(plan["risk"])
    assert risk.pop("wall_ms") > 0.0
    expected = assess(result, Uncertainty(**asked), samples=60, seed=7)
    assert risk == expected  # the same draws: the same numbers, bit for bit
    assert plan["request"]["uncertainty"] == Uncertainty(**asked).to_dict()
    assert plan["request"]["risk"] == {
        "samples": 60,
        "seed": 7,
        "sample_flights": 0,
        "replan_hz": 0.0,
        "replan_samples": schemas.DEFAULT_REPLAN_SAMPLES,
    }


def test_a_plan_has_the_default_risk_and_none_when_turned_off(planner, paper_result):
    assert paper_result.risk is not None and paper_result.risk["samples"] == 500
    off = planner.plan({**PAPER_REQUEST, "risk": {"samples": 0}}).to_dict()
    assert off["status"] == "optimal" and "risk" not in off
    assert schemas.Plan.model_validate(off).risk is None


def test_another_seed_other_figures(paper_plan):
    def one(seed):
        scenario = dataclasses.replace(
            paper_plan.scenario,
            risk=dataclasses.replace(paper_plan.scenario.risk, samples=40, seed=seed),
        )
        return assess_scenario(dataclasses.replace(paper_plan, scenario=scenario))

    a, b, again = one(1), one(2), one(1)
    assert a["open_loop"]["landing_along_m"] != b["open_loop"]["landing_along_m"]
    assert a["open_loop"] == again["open_loop"] and a["closed_loop"] == again["closed_loop"]


def _state(plan: dict, index: int) -> dict:
    s = plan["trajectory"][index]
    return {
        "position_m": s["position_m"],
        "velocity_mps": s["velocity_mps"],
        "pitch_rad": s["pitch_rad"],
    }


def test_a_replan_has_no_risk_unless_it_asks(planner, paper_result):
    plan = paper_result.to_dict()
    quiet = planner.replan(plan, {"state": _state(plan, 10)}).to_dict()
    assert quiet["status"] == "optimal" and "risk" not in quiet
    assert quiet["request"]["risk"]["samples"] == 0
    asked = planner.replan(
        plan, {"state": _state(plan, 10), "risk": {"samples": 30, "seed": 3}}
    ).to_dict()
    assert (asked["risk"]["samples"], asked["risk"]["seed"]) == (30, 3)
    # The stored plan's uncertainty, not the defaults.
    assert asked["risk"]["uncertainty"] == plan["request"]["uncertainty"]


def test_sampled_flights_are_the_monte_carlos_first_closed_loop_flights(paper_plan):
    count, samples = 3, 50
    u = Uncertainty()
    figures = assess(paper_plan, u, samples=samples, seed=5, sample_flights=count)
    flights = figures["sample_flights"]
    closed = monte_carlo(paper_plan, u, samples, seed=5).closed_loop
    east, north = paper_plan.heading_xy
    assert len(flights) == count
    for c, flight in enumerate(flights):
        x, y, _ = flight["landing_m"]
        assert x * east + y * north == pytest.approx(closed.along[c], abs=1e-9)
        assert -x * north + y * east == pytest.approx(closed.across[c], abs=1e-9)
        assert flight["min_clearance_m"] == pytest.approx(closed.min_clearance[c], abs=1e-9)
        path = np.array(flight["path_m"])
        assert 10 <= len(path) <= 60
        start = paper_plan.to_enu(paper_plan.states[0, 0], paper_plan.states[0, 2])
        assert path[0] == pytest.approx(start, abs=1e-9)
        assert math.dist(flight["release_m"][:2], flight["landing_m"][:2]) < 20.0
    # The flights differ: they are samples, not the plan.
    assert len({round(f["landing_m"][0], 6) for f in flights}) == count
