"""The service's limits on a request's fields, read from :mod:`schemas`, never written twice.

Each GUI input takes exactly the range the service accepts: its bounds come
from the pydantic field's ``ge``/``le`` (or ``gt``/``lt``) constraints, so a
value the operator can type is a value the service takes.
"""

from __future__ import annotations

from dataclasses import dataclass

import annotated_types
from pydantic import BaseModel

import schemas


@dataclass(frozen=True)
class Bounds:
    """The closed range ``[lower, upper]`` of one request field (None: unbounded)."""

    lower: float | None
    upper: float | None


def field_bounds(model: type[BaseModel], field: str) -> Bounds:
    """The bounds of ``model.field`` as the schema validates them.

    An exclusive bound (``gt``/``lt``) is returned as is: the inputs only use
    the closed ones, and the schema still refuses the bound itself.
    """
    info = model.model_fields[field]
    lower: float | None = None
    upper: float | None = None
    for constraint in info.metadata:
        if isinstance(constraint, annotated_types.Ge):
            lower = float(constraint.ge)  # type: ignore[arg-type]
        elif isinstance(constraint, annotated_types.Gt):
            lower = float(constraint.gt)  # type: ignore[arg-type]
        elif isinstance(constraint, annotated_types.Le):
            upper = float(constraint.le)  # type: ignore[arg-type]
        elif isinstance(constraint, annotated_types.Lt):
            upper = float(constraint.lt)  # type: ignore[arg-type]
    return Bounds(lower, upper)


FIELD_MODELS: dict[str, tuple[type[BaseModel], str]] = {
    "site_lat_deg": (schemas.GeodeticPoint, "lat_deg"),
    "site_lon_deg": (schemas.GeodeticPoint, "lon_deg"),
    "site_alt_m": (schemas.GeodeticPoint, "alt_m"),
    "wind_speed_mps": (schemas.Wind, "speed_mps"),
    "wind_from_deg": (schemas.Wind, "from_bearing_deg"),
    "grade_percent": (schemas.Terrain, "grade_percent"),
    "uphill_deg": (schemas.Terrain, "uphill_bearing_deg"),
    "payload_kg": (schemas.Payload, "mass_kg"),
    "pump_flow_kg_per_s": (schemas.PumpRelease, "flow_kg_per_s"),
    "hole_area_m2": (schemas.BucketRelease, "hole_area_m2"),
    "base_area_m2": (schemas.BucketRelease, "base_area_m2"),
    "fluid_density_kg_per_m3": (schemas.BucketRelease, "fluid_density_kg_per_m3"),
    "vehicle_mass_kg": (schemas.Vehicle, "mass_kg"),
    "max_thrust_n": (schemas.Vehicle, "max_thrust_n"),
    "usable_thrust_fraction": (schemas.Vehicle, "usable_thrust_fraction"),
    "drag_k_kg_per_m": (schemas.Vehicle, "drag_k_kg_per_m"),
    "pitch_gain_per_s": (schemas.Vehicle, "pitch_gain_per_s"),
    "start_distance_m": (schemas.Start, "distance_m"),
    "start_altitude_m": (schemas.Start, "altitude_m"),
    "start_speed_mps": (schemas.Start, "speed_mps"),
    "heading_deg": (schemas.HeadingSector, "min_deg"),
    "sector_min_deg": (schemas.HeadingSector, "min_deg"),
    "sector_max_deg": (schemas.HeadingSector, "max_deg"),
    "min_clearance_m": (schemas.Constraints, "min_clearance_m"),
    "nodes_approach": (schemas.Nodes, "approach"),
    "nodes_release": (schemas.Nodes, "release"),
    "nodes_recovery": (schemas.Nodes, "recovery"),
    "max_ground_contact_probability": (schemas.Safety, "max_ground_contact_probability"),
    "risk_confidence": (schemas.Safety, "confidence"),
    "fire_radius_m": (schemas.FireZone, "radius_m"),
    "plume_height_m": (schemas.FireZone, "plume_height_m"),
}
"""Each bounded ControlValues field and the schema field it becomes in the request."""


def control_bounds(field: str) -> Bounds:
    """The service's bounds on the ControlValues field ``field``."""
    model, name = FIELD_MODELS[field]
    return field_bounds(model, name)


DEFAULT_MAX_DEADLINE_S = 30.0
"""The service's default ``FIREDROP_MAX_DEADLINE_S``: a setting of the service, not of
the schema, so the viewer cannot read it from there."""


def deadline_bounds(max_deadline_s: float) -> Bounds:
    """Per-plan deadline: from ``schemas.MIN_DEADLINE_S`` to the service's maximum.

    The maximum is the service's setting (``FIREDROP_MAX_DEADLINE_S``), not the
    schema's, so the viewer is told it (``firedrop view --max-deadline-s``).
    """
    return Bounds(schemas.MIN_DEADLINE_S, max_deadline_s)
