"""The pump (eq. 9): a constant outflow until the tank is empty."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Literal

import numpy as np

from planner.model.dynamics import rk4_step
from planner.model.errors import ScenarioError
from planner.model.release.base import (
    LOC,
    Actuator,
    Aim,
    PayloadParameters,
    PlaneDynamics,
    ReleaseDefaults,
    register_release_model,
)

if TYPE_CHECKING:
    from planner.model.vehicle import Vehicle


def pump_duration_s(payload_kg: float, release: PumpRelease) -> float:
    """tau_rel of the pump: the tank empties at a constant rate (eq. 9)."""
    return payload_kg / release.flow_kg_per_s


@register_release_model
@dataclass(frozen=True)
class PumpRelease(ReleaseDefaults):
    """Eq. 9: constant outflow ``dm/dt = -flow`` until the tank is empty.

    The release stage lasts exactly m_pyld / flow (a fixed tau_rel); the OCP
    parameter ``flow`` carries the rate.
    """

    model: Literal["pump"] = "pump"
    flow_kg_per_s: float = 2.0
    aim: Aim = "first"

    parameters = ("flow",)
    actuator: ClassVar[Actuator] = "pump"

    def parameter_values(self) -> dict[str, float]:
        return {"flow": self.flow_kg_per_s}

    @classmethod
    def stage_step(
        cls, vehicle: PlaneDynamics, x: list, u: list, dt: Any, j: Any, variables: Sequence
    ) -> list:
        par = vehicle.par
        # Augmented with the mass, dm/dt = -flow (eq. 9); RK4 is exact for it.
        mass0 = vehicle.m_loaded - par.release["flow"] * dt * j
        augmented = rk4_step(
            lambda z: vehicle.rhs(z[:5], z[5], u) + [-par.release["flow"]], [*x, mass0], dt
        )
        return augmented[:5]

    @classmethod
    def payload_left(
        cls, par: PayloadParameters, dt: Any, variables: Mapping[str, Any], j: int
    ) -> Any:
        return par.m_pyld - par.release["flow"] * dt * j

    def fixed_duration_s(self, payload_kg: float) -> float | None:
        return pump_duration_s(payload_kg, self)

    @classmethod
    def guess_duration_s(cls, values: PayloadParameters) -> float:
        return values.m_pyld / values.release["flow"]

    @classmethod
    def flight_rate(
        cls, par: Mapping[str, Any], x: list, thrust: Any, mass: Any, payload: Any
    ) -> Any:
        return par["flow"]  # eq. 9

    def outflow_time_scale(self, payload_kg: np.ndarray, planned_kg: float) -> np.ndarray:
        return payload_kg / planned_kg  # the same flow: the time goes with the mass (eq. 9)

    def release_payloads(
        self, payload_kg: float, elapsed_s: np.ndarray, variables: Mapping[str, np.ndarray]
    ) -> tuple[np.ndarray, np.ndarray]:
        left = np.maximum(payload_kg - self.flow_kg_per_s * elapsed_s, 0.0)
        return left, left

    def dense_rate(
        self, states: np.ndarray, thrust: np.ndarray, mass: np.ndarray, drag_vertical: np.ndarray
    ) -> np.ndarray:
        return np.full(len(mass), -self.flow_kg_per_s)

    def check_duration(
        self, payload_kg: float, vehicle: Vehicle, intervals: int, longest_s: float
    ) -> None:
        duration = pump_duration_s(payload_kg, self)
        if duration > longest_s:
            raise ScenarioError(
                f"{LOC}.flow_kg_per_s",
                f"the pump needs {duration:.1f} s to empty the tank, more than the "
                f"{longest_s:g} s that {intervals} release intervals allow; raise the flow "
                "or the release nodes",
                self.flow_kg_per_s,
                payload_kg / longest_s,
            )
