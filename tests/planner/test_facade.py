"""The planner's one typed path: schemas models (or its own objects) in, PlanResult out."""

import pytest

import schemas
from planner import Planner, ReplanInputs, Scenario, ScenarioError, VehicleState
from planner.model.scenario import Wind

SMALL = {"approach": 16, "release": 4, "recovery": 16}
REQUEST = {
    "payload": {"mass_kg": 0.85},
    "constraints": {"heading_deg": 0.0},
    "nodes": SMALL,
    "risk": {"samples": 0},
    "conventional": {"enabled": False},
    "target": {"lat_deg": 47.0, "lon_deg": 8.0, "alt_m": 420.0},
    "name": "ridge drop",
}


@pytest.fixture(scope="module")
def planned(planner: Planner):
    return planner.plan(schemas.PlanRequest.model_validate(REQUEST))


def test_a_schemas_request_plans_as_its_json_does(planner: Planner, planned):
    from_json = planner.plan(REQUEST)
    assert planned.status == from_json.status == "optimal"
    assert planned.raw is not None and from_json.raw is not None
    assert planned.raw.cost == pytest.approx(from_json.raw.cost, abs=1e-9)
    # The plan carries the request with its defaults, the target and the name among them.
    assert planned.request == from_json.request
    assert planned.request["target"]["alt_m"] == 420.0 and planned.request["name"] == "ridge drop"
    schemas.Plan.model_validate(planned.to_dict())


def test_a_scenario_plans_as_its_request_does(planner: Planner, planned):
    scenario = Scenario.from_request(schemas.PlanRequest.model_validate(REQUEST))
    again = planner.plan(scenario)
    assert again.raw is not None and planned.raw is not None
    assert again.raw.cost == pytest.approx(planned.raw.cost, abs=1e-9)


def _state_along(plan: dict, seconds: float) -> dict:
    sample = min(plan["trajectory"], key=lambda s: abs(s["t_s"] - seconds))
    return {k: sample[k] for k in ("position_m", "velocity_mps", "pitch_rad")}


def test_a_replan_of_the_result_is_the_replan_of_its_json(planner: Planner, planned):
    # In process the closed loop re-plans from the PlanResult itself; a service from the
    # stored JSON: the same state and wind give the same optimum, to the warm solve's
    # tolerance (the two place the state in time on different samples of the approach).
    stored = planned.to_dict()
    state = _state_along(stored, 0.3)
    asked = ReplanInputs(
        VehicleState(tuple(state["position_m"]), tuple(state["velocity_mps"]), state["pitch_rad"]),
        Wind(speed_mps=1.0, from_bearing_deg=90.0),
    )
    typed = planner.replan(planned, asked)
    request = schemas.ReplanRequest.model_validate(
        {"state": state, "wind": {"speed_mps": 1.0, "from_bearing_deg": 90.0}}
    )
    from_json = planner.replan(stored, request)
    assert typed.status == from_json.status == "optimal"
    assert typed.raw is not None and from_json.raw is not None
    assert typed.raw.cost == pytest.approx(from_json.raw.cost, abs=1e-3)
    assert typed.request["environment"]["wind"]["speed_mps"] == 1.0
    assert typed.request["name"] == "ridge drop"


def test_a_mapping_is_validated_once_on_the_way_in(planner: Planner):
    with pytest.raises(ScenarioError) as caught:
        planner.plan({"payload": {"mass_kg": -1.0}})
    assert caught.value.loc == "payload.mass_kg"
    with pytest.raises(ScenarioError) as caught:
        planner.replan({}, {"state": {"position_m": [0, 0, 0]}})
    assert caught.value.loc.startswith("state.")


def test_a_request_on_a_dem_needs_the_dem_handed_over_and_the_target(planner: Planner):
    from dem_files import ridge, site_tiff

    from planner import read_dem

    asked = {"payload": {"mass_kg": 0.85}, "environment": {"terrain": {"dem_id": "ridge"}}}
    with pytest.raises(ScenarioError) as caught:
        planner.plan(asked)
    assert caught.value.loc == "environment.terrain.dem_id" and "not given" in caught.value.message
    dem = read_dem(site_tiff(ridge), vertical_datum="egm96")
    with pytest.raises(ScenarioError) as caught:
        planner.plan(asked, dems={"ridge": dem})
    assert caught.value.loc == "target" and "needs the target" in caught.value.message
