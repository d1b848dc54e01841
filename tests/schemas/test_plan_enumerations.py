"""Every enumerated field of a plan comes from one list (schemas/core/enums.py), and the
planner writes those fields with the same types, so a value it can write is one the
schema takes."""

from __future__ import annotations

import typing

import pydantic

import schemas
from planner.model.release.base import release_model_names
from planner.ocp.layout import ProblemShape
from planner.ocp.shooting import FAILSAFE_STAGE
from planner.report.result import Omitted, PlanResult
from planner.risk.montecarlo import Outcomes
from schemas.core import enums as _enums

NAMED = {
    _enums.PlanStatus,
    _enums.StageName,
    _enums.ReleaseAim,
    _enums.ReleaseTrigger,
    _enums.OmittedPart,
    _enums.ParameterBound,
    _enums.ObstacleKind,
}


def _literals(model: type[pydantic.BaseModel], path: str, seen: set) -> list[tuple[str, object]]:
    """(dotted path, annotation) of every Literal-typed field under ``model``."""
    if model in seen:
        return []
    seen.add(model)
    found: list[tuple[str, object]] = []
    for name, info in model.model_fields.items():
        found += _visit(info.annotation, f"{path}.{name}", seen)
    return found


def _visit(annotation: object, path: str, seen: set) -> list[tuple[str, object]]:
    if typing.get_origin(annotation) is typing.Literal:
        return [(path, annotation)]
    if isinstance(annotation, type) and issubclass(annotation, pydantic.BaseModel):
        return _literals(annotation, path, seen)
    return [hit for arg in typing.get_args(annotation) for hit in _visit(arg, path, seen)]


def test_every_enumerated_field_the_planner_writes_is_a_named_list():
    # The request inside a plan is the client's, validated on the way in: not written.
    written = [
        (path, annotation)
        for path, annotation in _literals(schemas.Plan, "plan", set())
        if not path.startswith("plan.request.")
    ]
    assert {path for path, _ in written} >= {
        "plan.status",
        "plan.omitted.part",
        "plan.trajectory.stage",
        "plan.risk.open_loop.release_trigger",
    }
    inline = [path for path, annotation in written if annotation not in NAMED]
    assert inline == [], f"enumerations not listed in schemas/core/enums.py: {inline}"


def test_the_planner_types_them_with_the_schema_lists():
    assert typing.get_type_hints(PlanResult)["status"] == schemas.PlanStatus
    assert typing.get_type_hints(Omitted)["part"] == schemas.OmittedPart
    assert typing.get_type_hints(Outcomes)["trigger"] == schemas.ReleaseTrigger


def test_every_stage_the_ocp_names_is_a_stage_name():
    names = set(typing.get_args(schemas.StageName))
    for model in release_model_names():
        shape = ProblemShape(model, 20, 6, 20, heading_free=True, failsafe=True)
        assert {name for name, _ in shape.stages} <= names, model
    assert FAILSAFE_STAGE in names


def test_the_conventional_drop_omits_what_a_plan_omits():
    for part in typing.get_args(schemas.AssessedPart):
        conventional = schemas.conventional_part(part)
        assert conventional == f"conventional.{part}"
        assert conventional in schemas.OMITTED_PARTS
    assert set(schemas.OMITTED_PARTS) == set(typing.get_args(schemas.OmittedPart))


def test_a_replanning_omission_validates():
    """The omission issue 38 found: risk.replan_hz asked and not flown in the deadline."""
    omission = {"part": "risk.closed_loop_replanning", "reason": "not flown"}
    assert schemas.Omission.model_validate(omission).part == "risk.closed_loop_replanning"
    conventional = {"part": "conventional.risk.closed_loop_replanning", "reason": "not flown"}
    assert schemas.Omission.model_validate(conventional).part == conventional["part"]
