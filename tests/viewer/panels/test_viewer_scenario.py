"""A scenario file is the request, and loads back to the same request (viewer.panels.scenario)."""

import json

import pydantic
import pytest

import schemas
from viewer.panels.controls import ControlPanel, ControlValues, plan_request
from viewer.panels.scenario import (
    read_scenario,
    scenario_filename,
    scenario_json,
    values_from_request,
)

SCENARIOS = [
    ControlValues(),
    ControlValues(
        plan_name="ridge east",
        wind_speed_mps=6.0,
        wind_from_deg=270.0,
        grade_percent=30.0,
        uphill_deg=45.0,
        release_model="pump",
        pump_flow_kg_per_s=1.5,
        aim="centroid",
        heading_rule="fixed",
        heading_deg=123.0,
    ),
    ControlValues(
        release_model="bucket",
        heading_rule="sector",
        sector_min_deg=300.0,
        sector_max_deg=40.0,
        geodetic=True,
        target_east_m=12.0,
        target_north_m=-4.0,
        start_distance_m=80.0,
        nodes_recovery=30,
    ),
    ControlValues(
        failsafe=True,
        risk_bounded=True,
        max_ground_contact_probability=2e-3,
        risk_confidence=0.9,
        fire_radius_auto=False,
        fire_radius_m=12.5,
        plume_height_m=22.0,
        keep_out=True,
    ),
]


@pytest.mark.parametrize("values", SCENARIOS)
def test_a_saved_scenario_loads_back_to_the_same_request(values):
    request = plan_request(values)
    loaded = read_scenario(scenario_json(request))
    assert loaded == request
    again, carried = values_from_request(loaded, ControlValues())
    assert plan_request(again, carried) == request


def test_sections_no_control_sets_are_carried_along():
    fields = json.loads(scenario_json(plan_request(ControlValues())))
    fields["weights"] = {"time": 2.0, "release_altitude": 0.5, "release_speed": 1.0}
    fields["conventional"] = {"enabled": False, "trajectory": False}
    request = schemas.PlanRequest.model_validate(fields)
    values, carried = values_from_request(request, ControlValues())
    assert plan_request(values, carried) == request


def test_a_scenarios_safety_and_fire_zone_become_the_safety_controls():
    fields = json.loads(scenario_json(plan_request(ControlValues())))
    fields["safety"] = {"failsafe": "stuck_payload", "max_ground_contact_probability": 5e-4}
    fields["fire_zone"] = {"radius_m": 7.0, "plume_height_m": 18.0}
    request = schemas.PlanRequest.model_validate(fields)
    values, carried = values_from_request(request, ControlValues())
    assert "safety" not in carried and "fire_zone" not in carried
    assert values.failsafe and values.risk_bounded
    assert values.max_ground_contact_probability == 5e-4
    assert not values.fire_radius_auto and values.fire_radius_m == 7.0
    assert values.plume_height_m == 18.0
    assert plan_request(values, carried) == request


def test_the_file_is_named_after_the_plan():
    assert scenario_filename(plan_request(ControlValues())) == "firedrop-scenario.json"
    named = plan_request(ControlValues(plan_name="ridge / east"))
    assert scenario_filename(named) == "firedrop-ridge-east.json"


def test_a_file_that_is_not_a_request_says_what_is_wrong():
    with pytest.raises(ValueError, match="not JSON"):
        read_scenario(b"\x89PNG")
    with pytest.raises(pydantic.ValidationError, match="payload"):
        read_scenario(b'{"vehicle": {}}')


def test_the_panel_shows_a_loaded_scenario(viser_server):
    panel = ControlPanel(viser_server.gui)
    request = plan_request(SCENARIOS[1])
    panel.load(*values_from_request(request, panel.values()))
    assert panel.request() == request
    assert panel._handles["pump_flow_kg_per_s"].visible
    assert panel._handles["heading_deg"].visible
