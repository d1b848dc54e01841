"""The viewer's inputs take the service's limits, read from the schema (viewer.session.limits)."""

import dataclasses

import annotated_types
import pydantic
import pytest

import schemas
from viewer.panels import controls as c
from viewer.panels.controls import ControlPanel, ControlValues, plan_request
from viewer.session.limits import FIELD_MODELS, control_bounds, deadline_bounds, field_bounds


def test_bounds_are_the_schemas_ge_and_le():
    assert field_bounds(schemas.Nodes, "approach").lower == 4
    assert field_bounds(schemas.Nodes, "approach").upper == 200
    assert field_bounds(schemas.Wind, "from_bearing_deg").upper == 360.0
    assert deadline_bounds(30.0).lower == schemas.MIN_DEADLINE_S


WRAPPED_BEARINGS = {
    "wind_from_deg",
    "uphill_deg",
    "heading_deg",
    "sector_min_deg",
    "sector_max_deg",
}


@pytest.mark.parametrize("field", sorted(FIELD_MODELS))
def test_each_bound_is_taken_and_one_step_beyond_is_refused(field):
    bounds = control_bounds(field)
    assert bounds.lower is not None and bounds.upper is not None
    if _lower_is_exclusive(field):
        # gt 0 (the fire zone's radius and plume, the contact bound): the input's
        # minimum is the bound, which the service refuses, and just above it takes.
        with pytest.raises(pydantic.ValidationError):
            plan_request(_values_with(field, bounds.lower))
        plan_request(_values_with(field, bounds.lower + 1e-6))
        plan_request(_values_with(field, bounds.upper))
    else:
        for edge in (bounds.lower, bounds.upper):
            plan_request(_values_with(field, edge))  # the service takes the bound itself
    if field in WRAPPED_BEARINGS:
        return  # The controls send a bearing modulo 360: nothing beyond reaches the service.
    beyond = bounds.upper + (1 if "nodes" in field else bounds.upper * 0.01 + 1e-6)
    with pytest.raises(pydantic.ValidationError):
        plan_request(_values_with(field, beyond))


def _lower_is_exclusive(field: str) -> bool:
    model, name = FIELD_MODELS[field]
    return any(isinstance(m, annotated_types.Gt) for m in model.model_fields[name].metadata)


def _values_with(field: str, value: float) -> ControlValues:
    extra: dict = {"geodetic": True} if field.startswith("site_") else {}
    if field in ("hole_area_m2", "base_area_m2", "fluid_density_kg_per_m3"):
        # The hole must stay smaller than the base: a small hole, the largest base.
        extra = {"release_model": "bucket", "hole_area_m2": 1e-6, "base_area_m2": 10.0}
    if field == "pump_flow_kg_per_s":
        extra = {"release_model": "pump"}
    if field == "heading_deg":
        extra = {"heading_rule": "fixed"}
    if field.startswith("sector"):
        extra = {"heading_rule": "sector"}
    if field == "fire_radius_m":
        extra = {"fire_radius_auto": False}
    if field in ("max_ground_contact_probability", "risk_confidence"):
        extra = {"risk_bounded": True}
    if "nodes" in field:
        value = int(value)
    values = ControlValues(**extra)
    return dataclasses.replace(values, **{field: value})


def test_the_gui_inputs_have_the_schema_bounds(viser_server):
    panel = ControlPanel(viser_server.gui)
    for field in FIELD_MODELS:
        handle = panel._handles[field]
        bounds = control_bounds(field)
        assert (handle.min, handle.max) == (bounds.lower, bounds.upper), field
    deadline = panel._handles["deadline_s"]
    assert deadline.min == schemas.MIN_DEADLINE_S
    assert c.DEFAULT_MAX_DEADLINE_S == deadline.max
