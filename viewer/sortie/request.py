"""A sortie request: read from a file, or made from the current site and a typed fire line.

A file is exactly a ``SortieRequest`` (``POST /v1/sorties`` and ``firedrop sortie`` take
it as it is, e.g. examples/sortie.json). Made in the viewer, the sortie takes the site's
wind and terrain and the controls' vehicle, payload, start, clearance, nodes, safety and
fire zone; the heading is the route's (docs/sorties.md), so the controls' heading rule is
not sent; risk is off, as a sortie's default. Positions are typed as ``a, b; a, b; ...``:
metres east, north in the site frame, or WGS84 latitude, longitude in degrees.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Literal

import pymap3d

import schemas
from viewer.geometry.terrain import gradient, height
from viewer.panels.controls import ControlValues

CoordinateMode = Literal["site E, N (m)", "WGS84 lat, lon (deg)"]
COORDINATE_MODES: tuple[CoordinateMode, ...] = ("site E, N (m)", "WGS84 lat, lon (deg)")
VEHICLE_NAMES = ("alpha", "bravo", "charlie", "delta", "echo", "foxtrot")


def read_sortie(content: bytes) -> schemas.SortieRequest:
    """Parse a sortie file as the service would (pydantic's ValidationError if it is not
    one; a ValueError naming what was wrong if it is not JSON)."""
    try:
        fields = json.loads(content)
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"the file is not JSON ({exc}); see examples/sortie.json") from exc
    return schemas.SortieRequest.model_validate(fields)


def parse_positions(text: str, at_least: int = 1) -> list[tuple[float, float]]:
    """``"a, b; a, b"`` (or one pair a line) as pairs of numbers; a ValueError says which
    position is not a pair."""
    pairs = []
    chunks = [c.strip() for c in text.replace("\n", ";").split(";") if c.strip()]
    for k, chunk in enumerate(chunks):
        parts = [p for p in chunk.replace(",", " ").split() if p]
        try:
            a, b = (float(p) for p in parts)
        except ValueError:
            raise ValueError(
                f"position {k} ({chunk!r}) is not two numbers: type 'a, b; a, b; ...'"
            ) from None
        pairs.append((a, b))
    if len(pairs) < at_least:
        raise ValueError(f"needs at least {at_least} positions, got {len(pairs)}")
    return pairs


def to_lat_lon(
    values: ControlValues, pairs: list[tuple[float, float]], mode: CoordinateMode
) -> list[tuple[float, float]]:
    """Typed positions as (lat_deg, lon_deg): site metres through the site's WGS84 origin
    (on its terrain plane), degrees as they are."""
    if mode == "WGS84 lat, lon (deg)":
        return pairs
    r = gradient(values.grade_percent, values.uphill_deg)
    found = []
    for east, north in pairs:
        up = float(height(r, (east, north)))
        lat, lon, _ = pymap3d.enu2geodetic(
            east, north, up, values.site_lat_deg, values.site_lon_deg, values.site_alt_m
        )
        found.append((float(lat), float(lon)))
    return found


@dataclass(frozen=True)
class SortieInputs:
    """What the Sortie folder holds beside the controls."""

    line: str
    base: str
    mode: CoordinateMode = "site E, N (m)"
    hold_side: Literal["left", "right"] = "right"
    spacing_m: float = 100.0
    vehicles: int = 2


def sortie_request(
    inputs: SortieInputs, values: ControlValues, plan: schemas.PlanRequest
) -> schemas.SortieRequest:
    """The sortie of the typed line at the current site (``plan``: the controls' request).
    Raises ValueError for a position that is not a pair, pydantic's ValidationError for a
    field the schema refuses."""
    line = to_lat_lon(values, parse_positions(inputs.line, 2), inputs.mode)
    (base,) = to_lat_lon(values, parse_positions(inputs.base, 1)[:1], inputs.mode)
    vehicle = {
        "vehicle": plan.vehicle.model_dump(mode="json"),
        "payload": plan.payload.model_dump(mode="json"),
        "base": {"lat_deg": base[0], "lon_deg": base[1]},
    }
    count = max(1, min(int(inputs.vehicles), len(VEHICLE_NAMES)))
    return schemas.SortieRequest.model_validate(
        {
            "name": plan.name or "viewer sortie",
            "fire_line": {
                "type": "LineString",
                "coordinates": [[lon, lat] for lat, lon in line],
            },
            "hold_side": inputs.hold_side,
            "spacing_m": inputs.spacing_m,
            "environment": plan.environment.model_dump(mode="json"),
            "vehicles": [{"name": VEHICLE_NAMES[k], **vehicle} for k in range(count)],
            "drop": {
                "start": plan.start.model_dump(mode="json"),
                "constraints": {"min_clearance_m": plan.constraints.min_clearance_m},
                "nodes": plan.nodes.model_dump(mode="json"),
                "safety": plan.safety.model_dump(mode="json"),
                "fire_zone": plan.fire_zone.model_dump(mode="json"),
                "risk": {"samples": 0},
            },
        }
    )


def site_of(sortie: schemas.Sortie) -> dict[str, float | bool]:
    """The controls that put the viewer's site on the sortie's: geodetic, the origin at the
    line's first point at 0 m (the sortie's frame), the target there, its wind and slope."""
    environment = sortie.request.environment
    return {
        "geodetic": True,
        "site_lat_deg": sortie.origin.lat_deg,
        "site_lon_deg": sortie.origin.lon_deg,
        "site_alt_m": 0.0,
        "target_east_m": 0.0,
        "target_north_m": 0.0,
        "wind_speed_mps": environment.wind.speed_mps,
        "wind_from_deg": environment.wind.from_bearing_deg,
        "grade_percent": environment.terrain.grade_percent,
        "uphill_deg": environment.terrain.uphill_bearing_deg,
    }
