"""The uncertainty model of a drop: what firedrop does not know, as 1-sigma spreads.

Every default has its source in docs/risk.md ("Uncertainty model"); the
factors are grouped in :data:`FACTORS` so a sensitivity study can switch one
group on at a time (:meth:`Uncertainty.only`). The model is a frozen
dataclass of plain numbers, so it crosses process boundaries and prints as
JSON (:meth:`Uncertainty.to_dict`, :meth:`Uncertainty.from_dict`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Uncertainty:
    """1-sigma spreads (Gaussian unless said) of everything a plan takes as known.

    Vehicle (eqs. 6 and 13)
        thrust_scale_sigma : relative error of the thrust the motors give for a
            commanded f_th (battery sag, thrust-model fit).
        drag_k_sigma : relative error of the lumped drag k = rho C_D A (eq. 2).
        pitch_gain_sigma : relative error of K_theta (eq. 6).
        vehicle_mass_sigma_kg, payload_mass_sigma_kg : m_UAV and m_pyld (eqs. 8-11).
    Release (eqs. 8-11)
        gripper_latency_s, gripper_jitter_s : mean delay of the release after its
            command and its spread (immediate release; also the bucket's valve).
        pump_start_latency_s, pump_start_jitter_s : the same for the pump (eq. 9).
        stuck_detection_time_s : how long after the release mechanism should have let go
            the vehicle knows that the payload is stuck (the failsafe branch is flown
            from then: :meth:`stuck_detection_delay_s`).
    Wind (eqs. 7 and 13)
        wind_speed_error_sigma_mps : error of the planned mean-wind speed.
        wind_bearing_error_sigma_deg : error of its bearing; for a calm plan
            (no planned wind) the error's bearing is uniform.
        turbulence_wind_20ft_mps : W20 of the Dryden low-altitude model
            (MIL-F-8785C: sigma_w = 0.1 W20). None: the planned wind speed, at
            least ``calm_wind_20ft_mps``. 0 turns turbulence off.
        calm_wind_20ft_mps : the floor of W20 when it follows the plan.
    Navigation (closed loop only)
        position_noise_m, velocity_noise_mps : white noise of the estimate per axis.
        position_bias_m : a per-flight horizontal offset of the estimate (GNSS).
        altitude_bias_m : a per-flight offset of the height estimate.
    Payload
        payload_ballistic_coefficient_kg_per_m2 : beta = m / (C_D A) of the
            falling payload; None is the paper's ideal ballistic point (no drag).
        air_density_kg_per_m3 : rho of the payload's drag.
    """

    thrust_scale_sigma: float = 0.02
    drag_k_sigma: float = 0.08
    pitch_gain_sigma: float = 0.125
    vehicle_mass_sigma_kg: float = 0.02
    payload_mass_sigma_kg: float = 0.005
    gripper_latency_s: float = 0.02
    gripper_jitter_s: float = 0.01
    pump_start_latency_s: float = 0.15
    pump_start_jitter_s: float = 0.05
    stuck_detection_time_s: float = 0.2
    wind_speed_error_sigma_mps: float = 0.8
    wind_bearing_error_sigma_deg: float = 20.0
    turbulence_wind_20ft_mps: float | None = None
    calm_wind_20ft_mps: float = 2.5
    position_noise_m: float = 0.05
    velocity_noise_mps: float = 0.1
    position_bias_m: float = 0.75
    altitude_bias_m: float = 0.1
    payload_ballistic_coefficient_kg_per_m2: float | None = None
    air_density_kg_per_m3: float = 1.225

    def to_dict(self) -> dict[str, Any]:
        """The model as a JSON-ready dict (field name -> value)."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> Uncertainty:
        """The defaults with ``values`` replaced; an unknown name raises ValueError."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(
                f"unknown uncertainty fields {unknown}; expected some of {sorted(known)}"
            )
        return cls(**dict(values))

    def stuck_detection_delay_s(self, actuator: str) -> float:
        """From the planned release to the flight of the stuck-payload branch: the release
        mechanism's latency (``actuator`` "pump": the pump's start, else the gripper's),
        by when the payload should have left, plus the time to see that it did not."""
        latency = self.pump_start_latency_s if actuator == "pump" else self.gripper_latency_s
        return latency + self.stuck_detection_time_s

    @classmethod
    def none(cls) -> Uncertainty:
        """No uncertainty at all: every flight is the nominal plan."""
        return cls(**{name: _ZERO.get(name, 0.0) for name in _SPREADS})

    @classmethod
    def only(cls, factor: str, base: Uncertainty | None = None) -> Uncertainty:
        """:meth:`none` with one group of :data:`FACTORS` as in ``base`` (default: defaults)."""
        if factor not in FACTORS:
            raise ValueError(f"unknown factor {factor!r}; expected one of {sorted(FACTORS)}")
        base = base or cls()
        kept = {name: getattr(base, name) for name in FACTORS[factor]}
        return dataclasses.replace(cls.none(), **kept)


FACTORS: dict[str, tuple[str, ...]] = {
    "thrust": ("thrust_scale_sigma",),
    "drag": ("drag_k_sigma",),
    "pitch_gain": ("pitch_gain_sigma",),
    "mass": ("vehicle_mass_sigma_kg", "payload_mass_sigma_kg"),
    "release_timing": (
        "gripper_latency_s",
        "gripper_jitter_s",
        "pump_start_latency_s",
        "pump_start_jitter_s",
        "stuck_detection_time_s",
    ),
    "wind_error": ("wind_speed_error_sigma_mps", "wind_bearing_error_sigma_deg"),
    "turbulence": ("turbulence_wind_20ft_mps", "calm_wind_20ft_mps"),
    "navigation": ("position_noise_m", "velocity_noise_mps", "position_bias_m", "altitude_bias_m"),
    "payload_drag": ("payload_ballistic_coefficient_kg_per_m2",),
}
"""The factors of the sensitivity study (docs/risk.md), each a group of fields."""

_SPREADS = tuple(name for group in FACTORS.values() for name in group)
# What "nothing" is for the fields whose zero is not 0.0: no turbulence is W20 = 0
# (a calm floor of 0 too), no payload drag is None.
_ZERO: dict[str, Any] = {"payload_ballistic_coefficient_kg_per_m2": None}
