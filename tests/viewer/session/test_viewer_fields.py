"""Request paths and controls (viewer.session.fields): a refusal's path names its control."""

from __future__ import annotations

import dataclasses

import pytest

import schemas
from viewer.panels.controls import ControlValues, plan_request
from viewer.session.fields import (
    REQUEST_PATHS,
    change_words,
    changed_paths,
    controls_of,
    paths_named,
)

BASE = ControlValues()
NUDGES = {
    "payload_kg": 0.6,
    "wind_speed_mps": 4.0,
    "wind_from_deg": 90.0,
    "grade_percent": 20.0,
    "uphill_deg": 45.0,
    "vehicle_mass_kg": 3.5,
    "max_thrust_n": 60.0,
    "usable_thrust_fraction": 0.7,
    "drag_k_kg_per_m": 0.2,
    "pitch_gain_per_s": 5.0,
    "start_distance_m": 50.0,
    "start_altitude_m": 30.0,
    "start_speed_mps": 1.0,
    "min_clearance_m": 4.0,
    "nodes_approach": 30,
    "nodes_recovery": 30,
    "failsafe": True,
    "risk_confidence": 0.9,
    "fire_radius_auto": False,
    "plume_height_m": 20.0,
    "keep_out": True,
    "plan_name": "ridge",
    "geodetic": True,
}


@pytest.mark.parametrize("control", sorted(NUDGES))
def test_the_path_a_control_changes_names_that_control(control):
    """Derived from the request the controls make: nudge one, see which paths change."""
    before = plan_request(BASE)
    after = plan_request(dataclasses.replace(BASE, **{control: NUDGES[control]}))
    paths = changed_paths(before, after) or (["name"] if control == "plan_name" else [])
    assert paths, control
    assert control in controls_of(paths), (control, paths)
    assert set(REQUEST_PATHS[control]) & {p for path in paths for p in _prefixes(path)}


def _prefixes(path: str) -> list[str]:
    parts = path.split(".")
    return [".".join(parts[:k]) for k in range(1, len(parts) + 1)]


def test_a_reason_names_the_option_that_caused_it():
    reason = (
        "the risk bound (safety.max_ground_contact_probability = 0.001 at 95% confidence) "
        "cannot be met; no plan survives a stuck payload (safety.failsafe = stuck_payload)"
    )
    assert paths_named(reason) == ["safety.max_ground_contact_probability", "safety.failsafe"]
    assert controls_of(paths_named(reason)) == {
        "risk_bounded",
        "max_ground_contact_probability",
        "failsafe",
    }
    assert controls_of(["request.target"]) >= {"site_lat_deg", "geodetic"}
    assert controls_of(["payload.release"]) >= {"release_model", "pump_flow_kg_per_s"}


def test_what_differs_is_said_short():
    before = plan_request(BASE)
    after = plan_request(
        dataclasses.replace(BASE, grade_percent=20.0, failsafe=True, wind_speed_mps=3.0)
    )
    assert change_words(before, after) == "wind 3 m/s, slope 20 %, failsafe on"
    assert change_words(before, before) == "same inputs"
    named = schemas.PlanRequest.model_validate({**before.model_dump(), "name": "x"})
    assert change_words(before, named) == "same inputs", "a plan's name changes no drop"


def test_the_stale_note_names_the_inputs_and_keeps_its_words_while_a_slider_moves():
    from viewer.session.fields import change_names

    before = plan_request(BASE)
    names = {
        change_names(before, plan_request(dataclasses.replace(BASE, wind_speed_mps=w)))
        for w in (1.0, 1.5, 2.0, 7.5)
    }
    assert names == {"wind speed"}
    pump = plan_request(dataclasses.replace(BASE, release_model="pump", grade_percent=10.0))
    assert change_names(before, pump) == "release model, slope"
    assert change_names(before, before) == "nothing"
