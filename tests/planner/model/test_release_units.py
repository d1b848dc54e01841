"""Release models are units: the built-in three conform to the protocol, and a fourth
model defined here (no file under planner/ edited) is planned and verified."""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np
import pytest

import planner
import schemas
from planner.model.airframe import TruthModel
from planner.model.dynamics import rk4_step
from planner.model.errors import ScenarioError
from planner.model.feasibility import check_scenario
from planner.model.release import (
    RELEASE_MODELS,
    Actuator,
    Aim,
    BucketRelease,
    ImmediateRelease,
    PayloadParameters,
    PlaneDynamics,
    PumpRelease,
    ReleaseDefaults,
    ReleaseModel,
    register_release_model,
    release_from_fields,
    release_model_class,
)
from planner.model.scenario import Constraints, Nodes, Payload, Scenario
from planner.model.vehicle import Vehicle
from planner.ocp.layout import ProblemShape
from planner.ocp.parameters import BASE_PARAMETERS, OcpParameters
from planner.report.trajectory import sample

PAYLOAD_KG = 0.85
VEHICLE_KG = 3.02
DELAY_S = 0.6


@register_release_model
@dataclass(frozen=True)
class TwoStepRelease(ReleaseDefaults):
    """Two gates: a share of the payload leaves at t_rel, the rest ``delay_s`` later.

    The release stage lasts exactly ``delay_s`` (a fixed tau_rel) and flies with
    the part not yet released; a mass step at each end. Its own OCP parameters
    are the share and the delay. Only the first parcel is aimed (its two steps
    fall between the centroid's per-interval parcels).
    """

    model: Literal["two_step"] = "two_step"
    first_share: float = 0.5
    delay_s: float = DELAY_S
    aim: Aim = "first"

    parameters = ("first_share", "step_delay")
    actuator: ClassVar[Actuator] = "gripper"  # two latched gates

    def parameter_values(self) -> dict[str, float]:
        return {"first_share": self.first_share, "step_delay": self.delay_s}

    @classmethod
    def stage_step(
        cls, vehicle: PlaneDynamics, x: list, u: list, dt: Any, j: Any, variables: Sequence
    ) -> list:
        par = vehicle.par
        mass = par.m_uav + (1.0 - par.release["first_share"]) * par.m_pyld
        return rk4_step(lambda z: vehicle.rhs(z, mass, u), x, dt)

    @classmethod
    def payload_left(
        cls, par: PayloadParameters, dt: Any, variables: Mapping[str, Any], j: int
    ) -> Any:
        return par.m_pyld if j == 0 else (1.0 - par.release["first_share"]) * par.m_pyld

    def fixed_duration_s(self, payload_kg: float) -> float | None:
        return self.delay_s

    @classmethod
    def guess_duration_s(cls, values: PayloadParameters) -> float:
        return values.release["step_delay"]

    def flight_drops(self, intervals: int) -> tuple[tuple[int, float], ...]:
        return ((0, self.first_share), (intervals, 1.0))

    def outflow_time_scale(self, payload_kg: np.ndarray, planned_kg: float) -> np.ndarray:
        return np.ones_like(payload_kg)  # the second gate opens after delay_s, whatever the load

    def release_payloads(
        self, payload_kg: float, elapsed_s: np.ndarray, variables: Mapping[str, np.ndarray]
    ) -> tuple[np.ndarray, np.ndarray]:
        rest = (1.0 - self.first_share) * payload_kg
        nodes = np.full(len(elapsed_s), rest)
        nodes[0] = payload_kg  # just before the first gate opens
        intervals = np.full(len(elapsed_s), rest)
        intervals[-1] = 0.0  # the second gate opens at the stage's last node
        return nodes, intervals

    def check_duration(self, payload_kg: float, vehicle, intervals: int, longest_s: float) -> None:
        if self.delay_s > longest_s:
            raise ScenarioError(
                "payload.release.delay_s",
                f"the second gate opens after {self.delay_s:g} s, more than the {longest_s:g} s "
                f"that {intervals} release intervals allow",
                self.delay_s,
                longest_s,
            )


def _scenario(release: ReleaseModel, nodes: Nodes | None = None) -> Scenario:
    return Scenario(
        payload=Payload(PAYLOAD_KG, release),
        constraints=Constraints(heading_deg=0.0),
        nodes=nodes or Nodes(),
        # Re-flown in the plan's own model: the verification checks the model's maths.
        truth_model=TruthModel.planning(Vehicle()),
    )


# -- the protocol ---------------------------------------------------------------------


PROTOCOL_MEMBERS = [
    name
    for name in ("parameters", "node_variables", "actuator", *vars(ReleaseModel))
    if not name.startswith("_")
]


@pytest.mark.parametrize("cls", [ImmediateRelease, PumpRelease, BucketRelease, TwoStepRelease])
def test_release_models_have_every_member_of_the_protocol(cls):
    release = cls()
    for name in PROTOCOL_MEMBERS:
        assert hasattr(release, name), name
        member = inspect.getattr_static(ReleaseModel, name, None)
        if isinstance(member, classmethod):  # callable on the class: the OCP has only its name
            assert inspect.ismethod(getattr(cls, name)) and getattr(cls, name).__self__ is cls
    assert dataclasses.is_dataclass(cls) and cls.__dataclass_params__.frozen
    assert "model" in {f.name for f in dataclasses.fields(cls)}
    assert release_model_class(release.model) is cls
    assert set(release.parameter_values()) == set(cls.parameters)


@pytest.mark.parametrize("cls", [ImmediateRelease, PumpRelease, BucketRelease])
def test_a_built_in_model_reads_the_fields_of_its_request_schema(cls):
    # One contract: the planner's release fields are the schema's, no more, no fewer.
    schema_model = getattr(schemas, cls.__name__)
    assert {f.name for f in dataclasses.fields(cls)} == set(schema_model.model_fields)


def test_the_built_in_models_by_name():
    assert RELEASE_MODELS == ("immediate", "pump", "bucket")
    assert [release_model_class(m) for m in RELEASE_MODELS] == [
        ImmediateRelease,
        PumpRelease,
        BucketRelease,
    ]
    assert ImmediateRelease.stage_intervals(10) == 0  # a mass step (eq. 8)
    assert PumpRelease.stage_intervals(10) == BucketRelease.stage_intervals(10) == 10
    assert PumpRelease().fixed_duration_s(0.85) == pytest.approx(0.85 / 2.0)  # eq. 9
    assert BucketRelease().fixed_duration_s(0.85) is None
    assert BucketRelease.node_variables == ("s",)  # s = sqrt(m), eq. 11


def test_the_parameter_vector_is_the_base_and_the_models_own():
    for model in RELEASE_MODELS:
        cls = release_model_class(model)
        shape = ProblemShape(model, 4, cls.stage_intervals(3), 4, False)
        assert OcpParameters.names(shape) == BASE_PARAMETERS + cls.parameters
    assert PumpRelease.parameters == ("flow",)
    assert BucketRelease.parameters == ("hole_area", "base_area", "rho_f")
    assert ImmediateRelease.parameters == ()


def test_release_from_fields_builds_a_request_section():
    assert release_from_fields("pump", {"model": "pump", "flow_kg_per_s": 3.0}) == PumpRelease(
        flow_kg_per_s=3.0
    )
    assert release_from_fields("two_step", {"delay_s": 0.4}) == TwoStepRelease(delay_s=0.4)
    with pytest.raises(ScenarioError) as unknown:
        release_from_fields("sprinkler", {})
    assert unknown.value.loc == "payload.release.model"
    with pytest.raises(ScenarioError) as field:
        release_from_fields("bucket", {"flow_kg_per_s": 1.0})
    assert field.value.loc == "payload.release.flow_kg_per_s"


def test_a_second_class_may_not_take_a_registered_name():
    @dataclass(frozen=True)
    class Impostor(ReleaseDefaults):
        model: str = "pump"

    with pytest.raises(ValueError, match="already"):
        register_release_model(Impostor)
    assert release_model_class("pump") is PumpRelease


# -- a fourth model, planned and verified ----------------------------------------------


def test_the_fourth_models_own_duration_check():
    with pytest.raises(ScenarioError) as refused:
        check_scenario(_scenario(TwoStepRelease(delay_s=5.0), Nodes(40, 4, 40)))
    assert refused.value.loc == "payload.release.delay_s"


@pytest.fixture(scope="module")
def two_step_plan():
    fresh = planner.Planner()
    try:
        result = fresh.plan(_scenario(TwoStepRelease()))
    finally:
        fresh.close()
    assert result.status == "optimal", result.reason
    return result


def test_a_fourth_model_is_planned_and_verified(two_step_plan):
    plan, checks = two_step_plan.manoeuvre, two_step_plan.verification
    assert plan.shape.release_model == "two_step"
    assert [name for name, _ in plan.shape.stages] == ["approach", "release", "recovery"]
    assert plan.release_end_time - plan.release_time == pytest.approx(DELAY_S)  # fixed tau_rel
    # The re-flight with the model's two mass steps hits the target and keeps clear.
    assert checks.miss_distance_m < 0.2
    assert checks.min_clearance_m >= two_step_plan.scenario.constraints.min_clearance_m - 1e-3
    assert checks.max_state_error_m < 0.05


def test_the_fourth_models_mass_drops_in_two_steps(two_step_plan):
    plan = two_step_plan.manoeuvre
    samples = sample(plan, dt_s=0.02)
    t = np.array([s["t_s"] for s in samples])
    mass = np.array([s["mass_kg"] for s in samples])
    t_rel, t_end = plan.release_time, plan.release_end_time
    loaded, half, empty = VEHICLE_KG + PAYLOAD_KG, VEHICLE_KG + PAYLOAD_KG / 2, VEHICLE_KG
    assert np.allclose(mass[t < t_rel - 1e-9], loaded)
    assert np.allclose(mass[(t > t_rel + 1e-9) & (t < t_end - 1e-9)], half)
    assert np.allclose(mass[t > t_end + 1e-9], empty)
    assert ((t > t_rel) & (t < t_end)).sum() >= 10  # the stage is sampled, not skipped
