"""viewer.text.status: the service's message shown as it came, in a box of its tone."""

from __future__ import annotations

import pytest
from pydantic import ValidationError

import schemas
from viewer.panels.controls import ControlValues, plan_request, request_fields
from viewer.text.status import alert, validation_text


def test_an_alert_shows_the_text_escaped_with_its_line_breaks():
    text = "Scenario not flyable (HTTP 422): T/W = 0.52 < 1\n  payload.mass_kg: too heavy"
    box = alert(text, "error")
    assert "T/W = 0.52 &lt; 1\n  payload.mass_kg: too heavy" in box
    assert 'role="alert"' in box and 'class="firedrop-error"' in box
    assert "white-space:pre-wrap" in box


@pytest.mark.parametrize("tone", ["warning", "info"])
def test_only_an_error_is_an_alert(tone):
    box = alert("fine", tone)
    assert 'role="status"' in box and f'class="firedrop-{tone}"' in box


def test_validation_text_names_each_field():
    with pytest.raises(ValidationError) as refused:
        schemas.PlanRequest.model_validate({"payload": {"mass_kg": -1.0}})
    text = validation_text(refused.value)
    lines = text.splitlines()
    assert lines[0] == "The inputs do not make a valid request:"
    assert any(line.startswith("  payload.mass_kg: ") for line in lines[1:])


def test_a_bad_control_is_named_by_its_request_path_in_the_service_words():
    # A pump flow below the schema's 0.001 kg/s: the path is the request's own (no union
    # tag), and the message gives the limit, as the service's 422 does.
    values = ControlValues(release_model="pump", pump_flow_kg_per_s=0.0)
    with pytest.raises(ValidationError) as refused:
        plan_request(values)
    text = validation_text(refused.value, request_fields(values))
    assert any(
        line.startswith("  payload.release.flow_kg_per_s: must be at least 0.001")
        for line in text.splitlines()
    )
