"""Where the drops go: targets spaced along the fire line, offset to its held side.

A line of length L held at spacing s takes n = ceil(L / s) drops. Their places along
the line are a_k = (L - (n - 1) s) / 2 + k s: s apart, the run centred on the line,
each drop holding the stretch [a_k - s/2, a_k + s/2] of it. A target lies ``offset_m``
off the line at a_k, along its segment's normal towards the held side.

Without ``spacing_m`` the spacing is the payload's footprint along the line, the
smallest of the vehicles' (so every drop covers its stretch): a gradual release
(pump, bucket) lays v_nd t_rel of line (eq. 4's v_nd, loaded; t_rel the release's
duration, as ``planner.model.fire_zone`` has it), an immediate release (eq. 8)
:data:`IMMEDIATE_COVER_M`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

import schemas
from planner import Scenario, vehicle_envelope
from planner.model.fire_zone import release_duration_s
from sortie.errors import SortieInputError
from sortie.line import LocalLine, normal

IMMEDIATE_COVER_M = 10.0
"""Line one immediate release covers: the paper gives no splash width; set spacing_m."""
MIN_COVER_M = 2.0


@dataclass(frozen=True)
class Target:
    index: int
    along_m: float
    xy: np.ndarray
    """Local metres east, north."""
    tangent: np.ndarray
    """The line's unit direction there."""
    lat_deg: float
    lon_deg: float


def footprint_m(vehicle: schemas.SortieVehicle) -> float:
    """The line one drop of this vehicle covers (module docstring)."""
    if vehicle.payload.release.model == "immediate":
        return IMMEDIATE_COVER_M
    request = schemas.PlanRequest(vehicle=vehicle.vehicle, payload=vehicle.payload)
    scenario = Scenario.from_request(request)
    v_nd = vehicle_envelope(scenario.vehicle, scenario.payload.mass_kg).loaded.v_nd_mps or 0.0
    return max(MIN_COVER_M, v_nd * release_duration_s(scenario))


def spacing_of(request: schemas.SortieRequest) -> float:
    if request.spacing_m is not None:
        return request.spacing_m
    return min(footprint_m(v) for v in request.vehicles)


def drop_count(length_m: float, spacing_m: float) -> int:
    return max(1, math.ceil(length_m / spacing_m - 1e-9))


def place_targets(line: LocalLine, spacing_m: float, side: str, offset_m: float) -> list[Target]:
    """The targets (module docstring); raises :class:`SortieInputError` for too many."""
    length = line.length_m
    n = drop_count(length, spacing_m)
    if n > schemas.MAX_SORTIE_DROPS:
        raise SortieInputError(
            "spacing_m",
            f"makes {n} drops on a line of {length:.0f} m, more than a sortie plans "
            f"({schemas.MAX_SORTIE_DROPS}); give a spacing of at least "
            f"{length / schemas.MAX_SORTIE_DROPS:.1f} m, or split the line",
            round(spacing_m, 3),
            round(length / schemas.MAX_SORTIE_DROPS, 3),
        )
    first = (length - (n - 1) * spacing_m) / 2.0
    placed = []
    for k in range(n):
        along = min(max(first + k * spacing_m, 0.0), length)
        point, tangent = line.at(along)
        xy = point + offset_m * normal(tangent, side)
        lat, lon = line.to_geodetic(xy)[0]
        placed.append(Target(k, along, xy, tangent, float(lat), float(lon)))
    return placed


def covered_m(length_m: float, spacing_m: float, alongs: list[float]) -> float:
    """The line the drops at ``alongs`` hold: each its stretch, within the line."""
    total = 0.0
    for along in alongs:
        lo, hi = max(0.0, along - spacing_m / 2.0), min(length_m, along + spacing_m / 2.0)
        total += max(0.0, hi - lo)
    return total
