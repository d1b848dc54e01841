"""The fire zone of a scenario: the cylinder about the target that the exposure measures.

The request may leave the radius out; the default is fixed before any plan, from the
release alone, so the aggressive and the conventional drop meet the same zone:

    R = L / 2 + 5 m,   L = v_nd * t_rel

L is the footprint a release at the envelope speed v_nd (eq. 4, loaded) lays down
over the release duration t_rel (the pump's m_pyld / flow of eq. 9; the release
model's guess duration otherwise; 0 for the immediate release of eq. 8, whose
footprint is a point), and 5 m is the burning margin about the aimed point.
"""

from __future__ import annotations

from dataclasses import dataclass

import schemas
from planner.model.envelope import vehicle_envelope
from planner.model.release import PayloadValues
from planner.model.scenario import Scenario


@dataclass(frozen=True)
class Zone:
    """The zone's cylinder: ``radius_m`` about the target, up to ``plume_height_m`` above
    the terrain."""

    radius_m: float
    plume_height_m: float


def release_duration_s(scenario: Scenario) -> float:
    """t_rel of the default radius: 0 for a mass step (eq. 8), the model's fixed duration
    (the pump's m_pyld / flow, eq. 9), else its guess duration."""
    release = scenario.payload.release
    if scenario.release_intervals == 0:
        return 0.0
    fixed = release.fixed_duration_s(scenario.payload.mass_kg)
    if fixed is not None:
        return float(fixed)
    values = PayloadValues(scenario.payload.mass_kg, release.parameter_values())
    return float(type(release).guess_duration_s(values))


def default_radius_m(scenario: Scenario) -> float:
    """R = v_nd t_rel / 2 + 5 m (module docstring)."""
    v_nd = vehicle_envelope(scenario.vehicle, scenario.payload.mass_kg).loaded.v_nd_mps or 0.0
    return 0.5 * v_nd * release_duration_s(scenario) + schemas.FIRE_MARGIN_M


def zone_of(scenario: Scenario) -> Zone:
    """The scenario's zone: its request's radius or the default, and its plume height."""
    fire = scenario.fire_zone
    radius = fire.radius_m if fire.radius_m is not None else default_radius_m(scenario)
    return Zone(radius_m=float(radius), plume_height_m=float(fire.plume_height_m))
