"""The OpenAPI document reads well: every field described, titles readable, examples given.

Walks ``create_app().openapi()`` (no server needed: the document is built from
the routes and ``schemas``), so a field anyone adds without a description, or
an operation without an example, fails here by name.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from schemas.core.base import readable_title
from server.main import create_app


@pytest.fixture(scope="module")
def document() -> dict[str, Any]:
    return create_app().openapi()


def properties(document: dict[str, Any]) -> Iterator[tuple[str, str, dict[str, Any]]]:
    """(model, property, schema) of every property of every component schema."""
    for model, schema in document["components"]["schemas"].items():
        for name, prop in (schema.get("properties") or {}).items():
            yield model, name, prop


def pydantic_title(name: str) -> str:
    """The title pydantic generates when a model does not say one."""
    return name.replace("_", " ").title()


def test_every_property_has_a_description(document):
    missing = [
        f"{model}.{name}"
        for model, name, prop in properties(document)
        if not prop.get("description")
    ]
    assert missing == [], f"{len(missing)} properties without a description: {missing}"


def test_no_property_has_a_generated_title(document):
    generated = [
        f"{model}.{name}: {prop['title']!r}"
        for model, name, prop in properties(document)
        if "_" in name and prop.get("title") == pydantic_title(name)
    ]
    assert generated == []


def test_titles_name_the_unit():
    assert readable_title("speed_mps") == "Speed (m/s)"
    assert readable_title("flow_kg_per_s") == "Flow (kg/s)"
    assert readable_title("position_m") == "Position (m)"
    assert readable_title("status") == "Status"
    assert readable_title("s") == "S"  # a bare unit word is a name, not a unit


def operations(document: dict[str, Any]) -> Iterator[tuple[str, dict[str, Any]]]:
    for path, ops in document["paths"].items():
        for method, op in ops.items():
            yield f"{method.upper()} {path}", op


def has_example(op: dict[str, Any], document: dict[str, Any]) -> bool:
    """An example of the request body, or of every required parameter when it has none.

    A file body (a DEM's GeoTIFF) has no example to give: it must say what file to send,
    and its parameters give examples."""
    body = op.get("requestBody")
    media = (body or {}).get("content", {}).get("application/json")
    if media is not None:
        if media.get("examples") or media.get("example"):
            return True
        ref = media["schema"].get("$ref", "")
        schema = document["components"]["schemas"].get(ref.rsplit("/", 1)[-1], {})
        return bool(schema.get("examples") or schema.get("example"))
    if body is not None and not body.get("description"):
        return False
    params = op.get("parameters", [])
    return all(
        p.get("example") is not None or p.get("examples") or p["schema"].get("examples")
        for p in params
    )


def test_every_parameter_has_a_description(document):
    missing = [
        f"{name} {p['name']}"
        for name, op in operations(document)
        for p in op.get("parameters", [])
        if not p.get("description")
    ]
    assert missing == []


def test_every_operation_has_an_example(document):
    without = [name for name, op in operations(document) if not has_example(op, document)]
    assert without == []


def test_request_examples_are_valid_requests(document):
    """Each body example validates as the operation's model: an example that lies fails."""
    import schemas

    for _name, op in operations(document):
        media = (op.get("requestBody") or {}).get("content", {}).get("application/json")
        if media is None:  # no body, or a file
            continue
        model = getattr(schemas, media["schema"]["$ref"].rsplit("/", 1)[-1])
        for example in (media.get("examples") or {}).values():
            model.model_validate(example["value"])
        for example in document["components"]["schemas"][model.__name__].get("examples", []):
            model.model_validate(example)


def test_risk_samples_are_documented_as_zero_or_two_and_more(document):
    samples = document["components"]["schemas"]["RiskSettings"]["properties"]["samples"]
    assert samples["type"] == "integer"
    assert {"const": 0} in samples["anyOf"]
    assert {"minimum": 2, "maximum": 5000} in samples["anyOf"]
    assert "minimum" not in samples  # the document's bound is the validator's, not ge=0


@given(st.integers(-10, 6000))
def test_the_document_and_the_validator_agree_on_risk_samples(document, samples):
    """A value the document admits is accepted, one it refuses is refused, at risk.samples
    with the schemas' one wording ("must be at least 2 (got 1)")."""
    import jsonschema
    from pydantic import ValidationError

    import schemas

    schema = document["components"]["schemas"]["RiskSettings"]["properties"]["samples"]
    documented = jsonschema.Draft202012Validator(schema).is_valid(samples)
    try:
        schemas.RiskSettings(samples=samples)
        accepted = True
    except ValidationError as exc:
        accepted = False
        [error] = schemas.field_errors(exc.errors())
        assert error.loc == "samples" and error.value == samples
        assert error.message.startswith("must be at")
    assert accepted == documented
    if samples == 1:
        assert not accepted


def test_every_export_format_lists_its_media_type_and_an_example(document):
    """Each ``format`` of the trajectory export is documented under the media type it
    answers in (``MEDIA_TYPES``, what the route sends), with an example of its text."""
    from typing import get_args

    from server.api.routes.trajectory import MEDIA_TYPES, Format

    answer = document["paths"]["/v1/plans/{plan_id}/trajectory"]["get"]["responses"]["200"]
    content = answer["content"]
    assert set(MEDIA_TYPES) == set(get_args(Format))  # every format has its media type
    for format in get_args(Format):
        media = MEDIA_TYPES[format].split(";")[0]
        assert media in content, f"format={format} answers {media}, not in the document"
        example = content[media]["examples"][format]["value"]
        if media == "application/json":
            assert isinstance(example, dict) and example
        else:
            assert isinstance(example, str) and "\n" in example
    assert "text/plain" in content and "text/csv" in content
    assert format in answer["description"]
