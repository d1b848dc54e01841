"""Bad input: a typed error naming the field, the value and the limit; never a traceback.

The schema refuses a field's type or range and the planner says so in the
schema's words (``schemas.field_errors``, as the service does); the planner's
own physics refuses what needs several fields.
"""

import math

import pytest
from pydantic import ValidationError

from planner import Planner, ScenarioError, check_request, envelope_dict
from schemas import PlanRequest, field_errors


def _with(path: str, value):
    request = {"payload": {"mass_kg": 0.85}}
    node = request
    keys = path.split(".")
    for key in keys[:-1]:
        node = node.setdefault(key, {})
    node[keys[-1]] = value
    return request


def _refusal(request) -> ScenarioError:
    with pytest.raises(ScenarioError) as caught:
        check_request(request)
    return caught.value


# (field set, its value, the field the error names, words of its message)
SCHEMA_REFUSES = [
    ("vehicle.mass_kg", 0.0, "vehicle.mass_kg", "at least 0.05"),
    ("vehicle.mass_kg", 5e-324, "vehicle.mass_kg", "at least 0.05"),
    ("payload.mass_kg", -1.0, "payload.mass_kg", "at least 0.001"),
    ("vehicle.drag_k_kg_per_m", math.nan, "vehicle.drag_k_kg_per_m", "finite"),
    ("environment.wind.speed_mps", math.inf, "environment.wind.speed_mps", "finite"),
    ("payload.release", {"model": "catapult"}, "payload.release", "unknown 'model' 'catapult'"),
    ("payload.release", {"flow_kg_per_s": 2.0}, "payload.release", "needs 'model'"),
    (
        "payload.release",
        {"model": "pump", "flow_kg_per_s": 0.0},
        "payload.release.flow_kg_per_s",
        "at least 0.001",
    ),
    (
        "payload.release",
        {"model": "pump", "aim": "middle"},
        "payload.release.aim",
        "'first' or 'centroid'",
    ),
    (
        "payload.release",
        {"model": "bucket", "hole_area_m2": 0.02, "base_area_m2": 0.01},
        "payload.release",
        "must be smaller than base_area_m2",
    ),
    # The two the planner's own parser used to accept.
    ("payload.release", {"model": "immediate", "aim": "first"}, "payload.release.aim", "known"),
    (
        "constraints",
        {"heading_deg": 10.0, "heading_sector_deg": {"min_deg": 0.0, "max_deg": 90.0}},
        "constraints",
        "not both",
    ),
    (
        "constraints.heading_sector_deg",
        {"min_deg": 0.0},
        "constraints.heading_sector_deg.max_deg",
        "required",
    ),
    ("nodes.approach", 100000, "nodes.approach", "at most 200"),
    ("nodes.approach", 3, "nodes.approach", "at least 4"),
    ("nodes.recovery", 2.5, "nodes.recovery", "whole number"),
    ("vehicle.colour", "red", "vehicle.colour", "not a known field"),
    ("start.distance_m", "far", "start.distance_m", "must be a number"),
    ("start.distance_m", 2000.0, "start.distance_m", "at most 1000"),
    ("target", {"lat_deg": 91.0, "lon_deg": 0.0}, "target.lat_deg", "at most 90"),
    # The flight stack's limits: the floor below the usable share, the rate positive.
    (
        "vehicle",
        {"min_thrust_fraction": 0.5, "usable_thrust_fraction": 0.4},
        "vehicle.min_thrust_fraction",
        "less than 0.4",
    ),
    ("vehicle.min_thrust_fraction", 0.6, "vehicle.min_thrust_fraction", "at most 0.5"),
    ("vehicle.max_pitch_rate_deg_per_s", 0.0, "vehicle.max_pitch_rate_deg_per_s", "at least 1"),
    ("vehicle.drag_model", "quadratic", "vehicle.drag_model", "'per_axis' or 'vector'"),
    ("truth_model.motor_time_constant_s", -0.1, "truth_model.motor_time_constant_s", "at least 0"),
    ("verdict.require_flight_stack", "betaflight", "verdict.require_flight_stack", "'px4'"),
]


@pytest.mark.parametrize("path,value,loc,words", SCHEMA_REFUSES)
def test_the_planner_refuses_what_the_schema_refuses_in_its_words(path, value, loc, words):
    request = _with(path, value)
    with pytest.raises(ValidationError) as schema:
        PlanRequest.model_validate(request)
    expected = field_errors(schema.value.errors(), request)
    refused = _refusal(request)
    assert (refused.loc, refused.message) == (expected[0].loc, expected[0].message)
    assert [(e.loc, e.message) for e in refused.errors] == [(e.loc, e.message) for e in expected]
    assert refused.loc == loc
    assert words in refused.message


def test_every_refused_field_is_listed():
    request = {"payload": {"mass_kg": -1.0}, "start": {"altitude_m": 0.0}, "colour": "red"}
    refused = _refusal(request)
    assert [e.loc for e in refused.errors] == ["payload.mass_kg", "start.altitude_m", "colour"]
    assert refused.errors[0].limit == 0.001 and refused.errors[0].value == -1.0


def test_missing_payload_mass_is_named():
    assert _refusal({"payload": {}}).loc == "payload.mass_kg"


def test_a_request_that_is_not_an_object_is_refused():
    assert _refusal([1, 2, 3]).loc == "body"


# Physics: checks that need more than one field (planner.model.feasibility).
PHYSICS_REFUSES = [
    ("payload.mass_kg", 1.5, "payload.mass_kg", "cannot hover: T/W = 0.92"),
    ("vehicle.max_thrust_n", 30.0, "payload.mass_kg", "cannot hover"),
    ("start.altitude_m", 2.0, "start.altitude_m", "minimum clearance"),
    (
        "payload.release",
        {"model": "pump", "flow_kg_per_s": 0.01},
        "payload.release.flow_kg_per_s",
        "to empty the tank",
    ),
    ("start.distance_m", 900.0, "start.distance_m", "cannot be flown"),
]


@pytest.mark.parametrize("path,value,loc,words", PHYSICS_REFUSES)
def test_the_physics_refuses_what_the_schema_accepts(path, value, loc, words):
    request = _with(path, value)
    PlanRequest.model_validate(request)  # a valid request ...
    refused = _refusal(request)  # ... that cannot be flown
    assert refused.loc == loc
    assert words in refused.message
    assert [e.loc for e in refused.errors] == [loc]


def test_crosswind_drag_above_the_usable_thrust():
    # 16 m/s from the east across a northbound run: k w^2 = 0.17 * 256 = 43.5 N > 40.8 N.
    request = {
        "payload": {"mass_kg": 0.85},
        "environment": {"wind": {"speed_mps": 16.0, "from_bearing_deg": 90.0}},
        "constraints": {"heading_deg": 0.0},
    }
    refused = _refusal(request)
    assert refused.loc == "environment.wind.speed_mps"
    assert "crosswind" in refused.message and "eq. 7" in refused.message


def test_start_under_the_slope_at_a_fixed_heading():
    # A downhill run on 100 % grade: the terrain 20 m behind the target is 20 m up.
    request = {
        "payload": {"mass_kg": 0.85},
        "start": {"distance_m": 20.0, "altitude_m": 10.0},
        "environment": {"terrain": {"grade_percent": 100.0, "uphill_bearing_deg": 180.0}},
        "constraints": {"heading_deg": 0.0},
    }
    refused = _refusal(request)
    assert refused.loc == "start.altitude_m"
    assert refused.limit == pytest.approx(10.0 + 3.0 + 10.0)


@pytest.mark.parametrize(
    "state,wind,loc",
    [
        (
            {"position_m": [0, 1], "velocity_mps": [0, 0, 0], "pitch_rad": 0},
            None,
            "state.position_m",
        ),
        (
            {"position_m": [0, 1, 2], "velocity_mps": [0, 0, 0], "pitch_rad": 3.0},
            None,
            "state.pitch_rad",
        ),
        ({"position_m": [0, 1, 2], "velocity_mps": [0, 0, 0]}, None, "state.pitch_rad"),
        (
            {"position_m": [0, 1, 2], "velocity_mps": [0, 0, 0], "pitch_rad": 0},
            {"speed_mps": -1},
            "wind.speed_mps",
        ),
    ],
)
def test_a_replan_validates_the_state_and_wind_as_the_schema(state, wind, loc):
    # Refused before the previous plan is even read: as schemas.ReplanRequest refuses it.
    planner = Planner(helper=False)
    with pytest.raises(ScenarioError) as caught:
        planner.replan({}, {"state": state, "wind": wind})
    assert caught.value.loc == loc


def test_the_envelope_validates_the_vehicle_as_the_schema():
    with pytest.raises(ScenarioError) as caught:
        envelope_dict({"mass_kg": 0.0}, 0.85)
    assert caught.value.loc == "vehicle.mass_kg" and "at least 0.05" in caught.value.message
    with pytest.raises(ScenarioError) as caught:
        envelope_dict({}, -3.0)
    assert caught.value.loc == "payload_mass_kg"


def test_a_scenario_the_vehicle_cannot_fly_is_infeasible_with_a_reason(planner):
    # Into a 9.2 m/s headwind the loaded vehicle can hold the start but not out-fly the
    # wind, and 2 m above the clearance is too little height to trade for speed.
    request = {
        "payload": {"mass_kg": 0.85},
        "start": {"altitude_m": 5.0},
        "environment": {"wind": {"speed_mps": 9.2, "from_bearing_deg": 0.0}},
        "constraints": {"heading_deg": 0.0},
    }
    plan = planner.plan(request, max_wall_s=10.0).to_dict()
    assert plan["status"] == "infeasible"
    assert "headwind of 9.2 m/s" in plan["reason"]
    assert plan["trajectory"] == [] and "verification" not in plan
