"""One validator: the planner accepts every request the schema accepts and refuses the rest alike.

The requests are drawn from the schema itself: every field of every model
(release models, heading sectors, nodes and the target included), each number
within the bounds the schema declares, each field present or left to its
default. A new field or bound in ``schemas`` is drawn here without an edit.
"""

from __future__ import annotations

import math
import types
from dataclasses import asdict
from typing import Annotated, Any, Literal, Union, get_args, get_origin

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import BaseModel, ValidationError
from pydantic.fields import FieldInfo

from planner import Planner, ScenarioError
from planner.model.scenario import Scenario
from schemas import PlanRequest, ReplanRequest, field_errors

EXAMPLES = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# Strategies from the schema's declarations.


def _bounds(metadata: list) -> dict[str, Any]:
    """The ge/gt/le/lt and length bounds among a field's metadata (nested ones too)."""
    found: dict[str, Any] = {}
    for item in metadata:
        if isinstance(item, FieldInfo):
            found.update(_bounds(item.metadata))
        for name in ("ge", "gt", "le", "lt", "min_length", "max_length"):
            if getattr(item, name, None) is not None:
                found[name] = getattr(item, name)
    return found


def _value(annotation: Any, metadata: list) -> st.SearchStrategy:
    """Values of one annotated type, within its bounds."""
    origin = get_origin(annotation)
    if origin is Annotated:
        inner, *extra = get_args(annotation)
        return _value(inner, [*metadata, *extra])
    if origin in (Union, types.UnionType):
        return st.one_of([_value(arm, metadata) for arm in get_args(annotation)])
    if origin is Literal:
        return st.sampled_from(get_args(annotation))
    if origin is list:
        b = _bounds(metadata)
        (item,) = get_args(annotation)
        finite = st.floats(-1e4, 1e4) if item is float else _value(item, [])
        return st.lists(finite, min_size=b.get("min_length", 0), max_size=b.get("max_length"))
    if annotation is type(None):
        return st.none()
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return section(annotation)
    b = _bounds(metadata)
    if annotation is float:
        return st.floats(
            b.get("ge", b.get("gt")),
            b.get("le", b.get("lt")),
            exclude_min="gt" in b,
            exclude_max="lt" in b,
            allow_nan=False,
            allow_infinity=False,
        )
    if annotation is int:
        return st.integers(b.get("ge"), b.get("le"))
    if annotation is bool:
        return st.booleans()
    if annotation is str:
        return st.text(min_size=b.get("min_length", 0), max_size=b.get("max_length", 40))
    raise AssertionError(f"no strategy for {annotation!r}: teach tests/test_one_validator.py")


def _tag(field: FieldInfo) -> bool:
    """A one-valued Literal (a discriminated union's tag): always sent."""
    return get_origin(field.annotation) is Literal and len(get_args(field.annotation)) == 1


@st.composite
def section(draw, model: type[BaseModel]) -> dict[str, Any]:
    """One section (model) as JSON: required fields and tags always, the others maybe."""
    out = {}
    for name, field in model.model_fields.items():
        if field.is_required() or _tag(field) or draw(st.booleans()):
            out[name] = draw(_value(field.annotation, field.metadata))
    return out


# Requests the schema may refuse: one leaf broken.


def _leaves(model: type[BaseModel], path: tuple = ()) -> list[tuple[tuple, dict, FieldInfo]]:
    """(path, tags to send along the path, field) of every leaf field of ``model``."""
    leaves = []
    for name, field in model.model_fields.items():
        if get_origin(field.annotation) is list:  # a list (of models too) is one leaf
            leaves.append(((*path, name), {}, field))
            continue
        arms = [a for a in get_args(field.annotation) if a is not type(None)] or [field.annotation]
        models = [a for a in arms if isinstance(a, type) and issubclass(a, BaseModel)]
        if not models:
            leaves.append(((*path, name), {}, field))
        for sub in models:
            tags = {n: get_args(f.annotation)[0] for n, f in sub.model_fields.items() if _tag(f)}
            for leaf, inner_tags, leaf_field in _leaves(sub, (*path, name)):
                if not _tag(leaf_field):
                    leaves.append((leaf, {(*path, name): tags, **inner_tags}, leaf_field))
    return leaves


def _broken(field: FieldInfo) -> list[Any]:
    """Values the field must refuse: out of bounds, not finite, the wrong type."""
    b = _bounds([*field.metadata, *get_args(field.annotation)])
    bad: list[Any] = ["not-a-number", [1.0]]
    for name, sign in (("ge", -1), ("gt", -1), ("le", 1), ("lt", 1)):
        if name in b:
            edge = b[name]
            bad.append(edge if name in ("gt", "lt") else edge + sign * max(1.0, abs(edge)))
    if field.annotation is bool:  # strict: no "yes", no 1
        bad = ["yes", 2, [1.0]]
    elif str in (field.annotation, *get_args(field.annotation)):  # free text: length, type
        bad = [3, [1.0]]
        if "min_length" in b:
            bad.append("x" * (b["min_length"] - 1))
        if "max_length" in b:
            bad.append("x" * (b["max_length"] + 1))
    elif get_origin(field.annotation) is Literal:
        bad = ["nonsense", 3]
    elif get_origin(field.annotation) is list:
        bad = [[0.0, 1.0], "north"]
    elif float in (field.annotation, *get_args(field.annotation)):
        bad += [math.nan, math.inf]
    return bad


def _set(request: dict, path: tuple, value: Any, tags: dict) -> dict:
    node = request
    for depth, key in enumerate(path[:-1]):
        child = node.get(key)
        if not isinstance(child, dict):
            child = {}
        wanted = tags.get(path[: depth + 1], {})
        if any(child.get(k) != v for k, v in wanted.items()):
            child = dict(wanted)  # another release model: start its section afresh
        node[key] = child
        node = child
    node[path[-1]] = value
    return request


@st.composite
def broken(draw, model: type[BaseModel]) -> tuple[dict, str]:
    """A drawn request with one leaf set to a value its field refuses (or an unknown key)."""
    request = draw(section(model))
    path, tags, field = draw(st.sampled_from(_leaves(model)))
    if draw(st.integers(0, 9)) == 0:
        path, value = (*path[:-1], "colour"), "red"
    else:
        value = draw(st.sampled_from(_broken(field)))
    return _set(request, path, value, tags), ".".join(path)


def _schema_errors(request: Any, model: type[BaseModel] = PlanRequest) -> list | None:
    try:
        model.model_validate(request)
    except ValidationError as exc:
        return [(e.loc, e.message) for e in field_errors(exc.errors(), request)]
    return None


def _planner_errors(request: Any) -> list[tuple[str, str]] | None:
    try:
        Scenario.from_dict(request)
    except ScenarioError as exc:
        return [(e.loc, e.message) for e in exc.errors]
    return None


# The properties.


def _same_values(scenario: Scenario, request: PlanRequest) -> None:
    """The scenario carries the request's every value (the planner's defaults are not used)."""
    wanted = request.model_dump()
    sector = wanted["constraints"]["heading_sector_deg"]
    if sector is not None:
        wanted["constraints"]["heading_sector_deg"] = (sector["min_deg"], sector["max_deg"])
    got = asdict(scenario)
    assert got.pop("within_envelope") is False  # the planner's own flag (the conventional drop)
    assert got.pop("site") is None  # the DEM the planner was handed: none here
    assert got.pop("airspace") is None  # the obstacles in ENU the planner attaches: none yet
    assert got.pop("start_given") is None  # what a WGS84 start was given as: none here
    got_release = got["payload"]["release"]
    for key, value in wanted["payload"].pop("release").items():
        assert got_release[key] == value, key
    got["payload"].pop("release")
    assert got == wanted


@EXAMPLES
@given(section(PlanRequest))
def test_the_planner_accepts_every_request_the_schema_accepts(request):
    schema = _schema_errors(request)
    if schema is not None:  # a drawn pair the schema's validators refuse, e.g. hole >= base
        assert _planner_errors(request) == schema
        return
    scenario = Scenario.from_dict(request)
    validated = PlanRequest.model_validate(request)
    assert scenario == Scenario.from_request(validated)
    _same_values(scenario, validated)


@EXAMPLES
@given(broken(PlanRequest))
def test_the_planner_refuses_what_the_schema_refuses_naming_the_same_fields(drawn):
    request, broken_loc = drawn
    schema = _schema_errors(request)
    assert schema is not None, f"the schema accepted {broken_loc} = a refused value"
    # A list's refusal may name its items (``features.0``) rather than the list.
    assert any(loc == broken_loc or loc.startswith(broken_loc + ".") for loc, _ in schema)
    assert _planner_errors(request) == schema


@EXAMPLES
@given(st.one_of(section(ReplanRequest), broken(ReplanRequest).map(lambda drawn: drawn[0])))
def test_a_replan_validates_its_state_and_wind_as_the_schema(asked):
    # Refused ones are refused before the (empty) previous plan is read; valid ones reach it.
    schema = _schema_errors(asked, ReplanRequest)
    with pytest.raises(ScenarioError) as caught:
        PLANNER.replan({}, asked)
    got = [(e.loc, e.message) for e in caught.value.errors]
    if schema is None:
        assert got[0][0] == "plan"  # past validation: the empty previous plan is refused
    else:
        assert got == schema


PLANNER = Planner(helper=False)
"""Builds nothing until it plans: the replan property is refused before any solve."""


def test_the_two_disagreements_are_gone():
    base = {"payload": {"mass_kg": 0.85}}
    aim = {"payload": {"mass_kg": 0.85, "release": {"model": "immediate", "aim": "first"}}}
    both = {
        **base,
        "constraints": {"heading_deg": 1.0, "heading_sector_deg": {"min_deg": 0.0, "max_deg": 9.0}},
    }
    assert (
        _planner_errors(aim)
        == _schema_errors(aim)
        == [("payload.release.aim", "is not a known field; remove it or check its spelling")]
    )
    assert _planner_errors(both) == _schema_errors(both)
    assert [loc for loc, _ in _planner_errors(both)] == ["constraints"]
