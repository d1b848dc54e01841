"""The sortie of issue 36's "done when": a 300 m fire line, two vehicles, a base 400 m away."""

from __future__ import annotations

import math

LAT0, LON0 = 50.0755, 14.4378
A_M, E2 = 6_378_137.0, 6.69437999014e-3  # WGS84
_S2 = math.sin(math.radians(LAT0)) ** 2
NORTH_M = A_M * (1 - E2) / (1 - E2 * _S2) ** 1.5  # Meridian radius of curvature.
EAST_M = A_M / math.sqrt(1 - E2 * _S2) * math.cos(math.radians(LAT0))  # Parallel's radius.
SMALL_NODES = {"approach": 12, "release": 4, "recovery": 12}


def lonlat(east_m: float, north_m: float) -> list[float]:
    """A [lon, lat] this many metres from (LAT0, LON0): the ellipsoid's local radii."""
    lat = LAT0 + math.degrees(north_m / NORTH_M)
    lon = LON0 + math.degrees(east_m / EAST_M)
    return [lon, lat]


def local(lat_deg: float, lon_deg: float) -> tuple[float, float]:
    """Metres east and north of (LAT0, LON0) by the local radii: independent of pymap3d
    (good to centimetres over a few hundred metres)."""
    north = math.radians(lat_deg - LAT0) * NORTH_M
    east = math.radians(lon_deg - LON0) * EAST_M
    return east, north


def fire_line_request(**overrides) -> dict:
    base_lon, base_lat = lonlat(150.0, -400.0)
    vehicle = {
        "payload": {"mass_kg": 0.85},
        "base": {"lat_deg": base_lat, "lon_deg": base_lon},
        "cruise_speed_mps": 10.0,
        "refill_s": 45.0,
        "endurance_s": 600.0,
    }
    request = {
        "name": "done-when sortie",
        "fire_line": {"type": "LineString", "coordinates": [lonlat(0, 0), lonlat(299.5, 0)]},
        "hold_side": "right",
        "spacing_m": 100.0,
        "offset_m": 10.0,
        "vehicles": [{"name": "alpha", **vehicle}, {"name": "bravo", **vehicle}],
        "drop": {"nodes": dict(SMALL_NODES), "risk": {"samples": 0}},
    }
    request.update(overrides)
    return request
