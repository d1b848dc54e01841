"""How far a plan can be trusted: the uncertainty model and the risk settings of a request
(the Monte Carlo figures a plan carries are in ``schemas.plan.risk_figures``; docs/risk.md).

The uncertainty fields mirror ``planner.risk.Uncertainty`` one for one (names
and defaults; tests/schemas hold them to it). Every spread is one sigma.
"""

from typing import Annotated, Literal

from pydantic import Field, ValidationInfo, WithJsonSchema, field_validator
from pydantic_core import PydanticCustomError

from schemas.core.base import Strict

DEFAULT_RISK_SAMPLES = 500
"""Monte Carlo samples of a plan by default: enough for the figures' precision
(docs/risk.md), and fast enough to be on by default (bench/README.md, Risk)."""
MAX_RISK_SAMPLES = 5000
"""Upper bound: about 1.5 s of the worker's time, the most a plan should spend on its risk."""
MAX_SAMPLE_FLIGHTS = 32
"""Upper bound on the sampled closed-loop flights a plan carries (each about 50 points)."""


class Uncertainty(Strict):
    """What a plan takes as known and is not: 1-sigma spreads (Gaussian unless said).

    Defaults and their sources: docs/risk.md, "Uncertainty model".
    """

    thrust_scale_sigma: float = Field(
        0.02, ge=0.0, le=0.3, description="Relative error of the motors' thrust (-), eq. 13"
    )
    drag_k_sigma: float = Field(
        0.08, ge=0.0, le=0.5, description="Relative error of the lumped drag k (-), eq. 2"
    )
    pitch_gain_sigma: float = Field(
        0.125, ge=0.0, le=0.5, description="Relative error of K_theta (-), eq. 6"
    )
    vehicle_mass_sigma_kg: float = Field(0.02, ge=0.0, le=10.0, description="m_UAV (kg)")
    payload_mass_sigma_kg: float = Field(0.005, ge=0.0, le=10.0, description="m_pyld (kg)")
    gripper_latency_s: float = Field(
        0.02,
        ge=0.0,
        le=1.0,
        description="Mean delay from the release command to the payload leaving (s): the "
        "gripper of an immediate release, the bucket's valve",
    )
    gripper_jitter_s: float = Field(
        0.01, ge=0.0, le=0.5, description="Spread of the gripper's delay (s)"
    )
    pump_start_latency_s: float = Field(
        0.15, ge=0.0, le=2.0, description="Mean delay of the pump's outflow (s), eq. 9"
    )
    pump_start_jitter_s: float = Field(
        0.05, ge=0.0, le=1.0, description="Spread of the pump's delay (s)"
    )
    stuck_detection_time_s: float = Field(
        0.2,
        ge=0.0,
        le=5.0,
        description="Time to know the payload is stuck once the release mechanism's latency "
        "has passed (s): a failsafe plan's stuck flights fly its branch from then",
    )
    wind_speed_error_sigma_mps: float = Field(
        0.8,
        ge=0.0,
        le=10.0,
        description="Error of the planned mean wind's speed (m/s); for a calm plan the "
        "unknown wind's speed, from any bearing",
    )
    wind_bearing_error_sigma_deg: float = Field(
        20.0, ge=0.0, le=180.0, description="Error of the planned wind's bearing (deg)"
    )
    turbulence_wind_20ft_mps: float | None = Field(
        None,
        ge=0.0,
        le=40.0,
        description="W20 of the Dryden low-altitude turbulence, MIL-F-8785C (m/s; "
        "sigma_w = 0.1 W20). null: the planned wind speed, at least calm_wind_20ft_mps; "
        "0 turns turbulence off",
    )
    calm_wind_20ft_mps: float = Field(
        2.5, ge=0.0, le=20.0, description="The floor of W20 when it follows the plan (m/s)"
    )
    position_noise_m: float = Field(
        0.05, ge=0.0, le=5.0, description="White noise of the position estimate, per axis (m)"
    )
    velocity_noise_mps: float = Field(
        0.1, ge=0.0, le=5.0, description="White noise of the velocity estimate, per axis (m/s)"
    )
    position_bias_m: float = Field(
        0.75, ge=0.0, le=10.0, description="Per-flight horizontal offset of the estimate (m)"
    )
    altitude_bias_m: float = Field(
        0.1, ge=0.0, le=5.0, description="Per-flight offset of the height estimate (m)"
    )
    payload_ballistic_coefficient_kg_per_m2: float | None = Field(
        None,
        ge=1.0,
        le=100000.0,
        description="beta = m / (C_D A) of the falling payload (kg/m^2); null: the paper's "
        "ideal ballistic point, no drag",
    )
    air_density_kg_per_m3: float = Field(
        1.225, ge=0.3, le=1.5, description="rho of the payload's drag (kg/m^3; ISA sea level)"
    )


class TruthModel(Strict):
    """What the re-flight (verification) and the Monte Carlo fly: the vehicle as it flies,
    beside the planning model of eqs. 6 and 13. Every part is switchable; its defaults and
    sources: docs/risk.md, "The truth model"."""

    drag: Literal["vector", "per_axis"] = Field(
        "vector",
        description="vector: eq. 2, k |v - w| (v - w), the paper's own physics; per_axis: "
        "eq. 13, the paper's planning model",
    )
    motor_time_constant_s: float = Field(
        0.025,
        ge=0.0,
        le=0.5,
        description="First-order lag of the thrust behind its command, s (PX4's Gazebo x500 "
        "rotor model: 0.025 s spinning down); 0: the thrust at once, as eq. 13",
    )
    authority_thrust_fraction: float = Field(
        0.12,
        ge=0.0,
        le=0.5,
        description="Share of max_thrust_n below which the attitude torque fades linearly to "
        "none at zero thrust (PX4's MPC_THR_MIN: below it torque authority is lost); 0: "
        "full authority at any thrust, as eq. 6",
    )
    pitch_rate_limit: bool = Field(
        True,
        description="Saturate eq. 6's pitch rate at vehicle.max_pitch_rate_deg_per_s (the "
        "attitude controller's MC_PITCHRATE_MAX); false: eq. 6 as printed",
    )


SAMPLES_JSON_SCHEMA = {
    "type": "integer",
    "anyOf": [{"const": 0}, {"minimum": 2, "maximum": MAX_RISK_SAMPLES}],
}
"""``risk.samples`` as the document states it: 0 or 2..5000 (one flight has no spread),
so a client or a fuzzer generating from the schema never sends the refused 1."""


DEFAULT_REPLAN_SAMPLES = 20
MAX_REPLAN_SAMPLES = 200
MAX_REPLAN_HZ = 10.0


class RiskSettings(Strict):
    """Whether and how the plan's risk is assessed (a Monte Carlo of the plan)."""

    samples: Annotated[int, WithJsonSchema(SAMPLES_JSON_SCHEMA)] = Field(
        DEFAULT_RISK_SAMPLES,
        ge=0,
        le=MAX_RISK_SAMPLES,
        description="Monte Carlo samples: 0 turns the assessment off (the default of a "
        f"re-plan), otherwise 2 to {MAX_RISK_SAMPLES}",
    )
    seed: int = Field(1, ge=0, le=2**32 - 1, description="Same seed, same figures")
    sample_flights: int = Field(
        0,
        ge=0,
        le=MAX_SAMPLE_FLIGHTS,
        description="Sampled closed-loop flights to return in risk.sample_flights (the "
        "viewer draws them); at most samples",
    )

    replan_hz: float = Field(
        0.0,
        ge=0.0,
        le=MAX_REPLAN_HZ,
        description="Also fly the closed loop re-planning from the measured state at this "
        "rate during the approach (risk.closed_loop_replanning), Hz; 0 turns it off (the "
        "default): it solves one NLP per re-plan per sample, seconds per plan",
    )
    replan_samples: int = Field(
        DEFAULT_REPLAN_SAMPLES,
        ge=2,
        le=MAX_REPLAN_SAMPLES,
        description="Samples of the re-planning closed loop (the same draws flown by the "
        "tracker alone as well, for comparison)",
    )

    @field_validator("samples")
    @classmethod
    def _enough_samples(cls, samples: int) -> int:
        # One flight has no spread: 0 (off) or at least 2, worded as the bound it is.
        if samples == 1:
            raise PydanticCustomError(
                "greater_than_equal", "at least 2 (0 turns it off)", {"ge": 2}
            )
        return samples

    @field_validator("sample_flights")
    @classmethod
    def _flights_of_the_samples(cls, flights: int, info: ValidationInfo) -> int:
        samples = info.data.get("samples")
        if samples is not None and flights > samples:
            raise PydanticCustomError("less_than_equal", "at most samples", {"le": samples})
        return flights


NO_RISK = RiskSettings(samples=0)
"""The risk settings of a re-plan unless it asks: off."""
