"""The bucket with a hole (eqs. 10-11): Torricelli outflow driven by the felt gravity.

``dm/dt = -a_hole sqrt(2 (g + dv_z/dt) rho_f m / a_bucket)`` (eq. 11; rho_f under
the root, as printed, is dimensionally right).

The rate has an infinite slope at m = 0, which a Newton solver handles badly.
The OCP therefore carries s = sqrt(m) as extra decision variables, one per
release node: ``ds/dt = -(a_hole / 2) sqrt(2 rho_f (g + dv_z/dt) / a_bucket)``,
smooth and exact; the stage ends at s = 0. :mod:`planner.report.verify`
integrates eq. 11 in m itself, so the substitution is checked, not assumed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Literal

import casadi as ca
import numpy as np

from planner.model.dynamics import felt_gravity, rk4_step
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


@register_release_model
@dataclass(frozen=True)
class BucketRelease(ReleaseDefaults):
    """Eq. 11: Torricelli outflow through a hole, driven by the felt gravity.

    OCP parameters ``hole_area``, ``base_area`` and ``rho_f``; extra decision
    variables ``s`` = sqrt(payload left) at the release nodes, from sqrt(m_pyld)
    to 0; the stage's duration is free.
    """

    model: Literal["bucket"] = "bucket"
    hole_area_m2: float = 1.3e-3
    base_area_m2: float = 0.01
    fluid_density_kg_per_m3: float = 1000.0
    aim: Aim = "first"

    parameters = ("hole_area", "base_area", "rho_f")
    node_variables = ("s",)
    actuator: ClassVar[Actuator] = "gripper"  # the valve, as fast as the gripper

    def parameter_values(self) -> dict[str, float]:
        return {
            "hole_area": self.hole_area_m2,
            "base_area": self.base_area_m2,
            "rho_f": self.fluid_density_kg_per_m3,
        }

    @classmethod
    def variable_bounds(
        cls, values: PayloadParameters, intervals: int
    ) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        full = math.sqrt(values.m_pyld)
        lo, hi = np.zeros(intervals + 1), np.full(intervals + 1, full)
        lo[0] = full  # full at t_rel, empty at the stage's end
        hi[-1] = 0.0
        return {"s": (lo, hi)}

    @classmethod
    def stage_step(
        cls, vehicle: PlaneDynamics, x: list, u: list, dt: Any, j: Any, variables: Sequence
    ) -> list:
        par = vehicle.par

        def bucket_rhs(z):
            mass = par.m_uav + z[5] * z[5]
            g_f = vehicle.felt_gravity(z, u, mass)
            own = par.release
            rate = bucket_sqrt_rate(own["hole_area"], own["base_area"], own["rho_f"], g_f)
            return vehicle.rhs(z[:5], mass, u) + [-rate]

        return rk4_step(bucket_rhs, [*x, variables[0]], dt)

    @classmethod
    def payload_left(
        cls, par: PayloadParameters, dt: Any, variables: Mapping[str, Any], j: int
    ) -> Any:
        return variables["s"][j] * variables["s"][j]

    @classmethod
    def guess_variables(cls, values: PayloadParameters, intervals: int) -> dict[str, np.ndarray]:
        return {"s": np.sqrt(values.m_pyld) * np.linspace(1.0, 0.0, intervals + 1)}

    @classmethod
    def flight_rate(
        cls, par: Mapping[str, Any], x: list, thrust: Any, mass: Any, payload: Any
    ) -> Any:
        g_f = ca.fmax(felt_gravity(x, thrust, mass, par["drag_vertical"]), 0.0)
        return par["hole_area"] * ca.sqrt(2.0 * g_f * par["rho_f"] * payload / par["base_area"])

    def outflow_time_scale(self, payload_kg: np.ndarray, planned_kg: float) -> np.ndarray:
        # Under a constant felt gravity s = sqrt(m) falls linearly (eq. 11 in s): the
        # drain time goes with sqrt(m_pyld).
        return np.sqrt(payload_kg / planned_kg)

    def release_payloads(
        self, payload_kg: float, elapsed_s: np.ndarray, variables: Mapping[str, np.ndarray]
    ) -> tuple[np.ndarray, np.ndarray]:
        left = variables["s"] ** 2
        return left, left

    def dense_start(
        self, interval_mass: np.ndarray, variables: Mapping[str, np.ndarray]
    ) -> np.ndarray:
        return variables["s"][: len(interval_mass)]  # s, as in the OCP

    def dense_mass(self, vehicle_mass_kg: float, a: np.ndarray) -> np.ndarray:
        return vehicle_mass_kg + a * a

    def dense_rate(
        self, states: np.ndarray, thrust: np.ndarray, mass: np.ndarray, drag_vertical: np.ndarray
    ) -> np.ndarray:
        g_f = felt_gravity(list(states.T), thrust, mass, drag_vertical, ops=np)
        rate = bucket_sqrt_rate(
            self.hole_area_m2, self.base_area_m2, self.fluid_density_kg_per_m3, g_f, ops=np
        )
        return -rate

    def check_duration(
        self, payload_kg: float, vehicle: Vehicle, intervals: int, longest_s: float
    ) -> None:
        # Felt gravity in a pull-out is at most T/W g: the fastest the bucket can drain.
        fastest_g = vehicle.usable_thrust_n / vehicle.mass_kg
        duration = bucket_drain_time_s(payload_kg, fastest_g, self)
        if duration > longest_s:
            raise ScenarioError(
                f"{LOC}.hole_area_m2",
                f"the bucket needs at least {duration:.1f} s to empty, more than the "
                f"{longest_s:g} s that {intervals} release intervals allow; use a larger hole",
                self.hole_area_m2,
                self.hole_area_m2 * duration / longest_s,
            )


def bucket_outflow_kg_per_s(
    payload_kg: float, felt_gravity_mps2: float, release: BucketRelease
) -> float:
    """-dm/dt of eq. 11 for the fluid left in the bucket (kg/s, >= 0)."""
    if payload_kg <= 0.0 or felt_gravity_mps2 <= 0.0:
        return 0.0
    return release.hole_area_m2 * math.sqrt(
        2.0
        * felt_gravity_mps2
        * release.fluid_density_kg_per_m3
        * payload_kg
        / release.base_area_m2
    )


def bucket_drain_time_s(
    payload_kg: float, felt_gravity_mps2: float, release: BucketRelease
) -> float:
    """Time to empty the bucket under a constant felt gravity (closed form of eq. 11)."""
    rate = bucket_sqrt_rate(
        release.hole_area_m2,
        release.base_area_m2,
        release.fluid_density_kg_per_m3,
        felt_gravity_mps2,
    )
    return math.sqrt(payload_kg) / rate


def bucket_sqrt_rate(hole_area, base_area, fluid_density, felt_gravity, ops=ca):
    """-ds/dt with s = sqrt(m): (a_hole / 2) sqrt(2 rho_f g_f / a_bucket) (eq. 11).

    Works on floats, CasADi symbols and (with ``ops=numpy``) arrays. A felt
    gravity at or below zero (falling faster than free fall) stops the
    outflow; the smooth floor (within 0.005 m/s^2) keeps the derivative finite there.
    """
    g_f = 0.5 * (felt_gravity + ops.sqrt(felt_gravity * felt_gravity + 1e-4))
    return 0.5 * hole_area * ops.sqrt(2.0 * fluid_density * g_f / base_area)
