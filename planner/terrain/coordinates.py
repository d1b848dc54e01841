"""WGS84 points and the planner's ENU frame about the target; heights with their datum.

The ENU frame has its origin at the target's ground (:class:`Origin`, on
the WGS84 ellipsoid) and is pymap3d's: x east, y north, z up along the
ellipsoid's normal there. A point's height is meaningful only with its datum
(:class:`AbsoluteHeight`): the WGS84 ellipsoid, or mean sea level as the
EGM96 or EGM2008 geoid gives it; :func:`ellipsoidal_m` converts through
:mod:`planner.terrain.geoid`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pymap3d

from planner.terrain import geoid
from planner.terrain.dem import GEOID_MODELS, VerticalDatum

REQUEST_DATUMS: dict[str, VerticalDatum] = {"ellipsoid": "ellipsoid", "amsl": "egm96"}
"""A request's ``alt_datum`` (``schemas.GeodeticPoint``) as a vertical datum."""


@dataclass(frozen=True)
class AbsoluteHeight:
    """A height and what it is measured from (``ellipsoid``, ``egm96`` or ``egm2008``)."""

    value_m: float
    datum: VerticalDatum

    def __str__(self) -> str:
        names = {"ellipsoid": "above the WGS84 ellipsoid", "egm96": "AMSL (EGM96)"}
        return f"{self.value_m:.2f} m {names.get(self.datum, 'AMSL (EGM2008)')}"


@dataclass(frozen=True)
class Origin:
    """The ENU frame's origin: the target's ground, WGS84 latitude, longitude and
    ellipsoidal height."""

    lat_deg: float
    lon_deg: float
    h_ellipsoid_m: float = 0.0


def enu_of(origin: Origin, lat_deg: Any, lon_deg: Any, h_ellipsoid_m: Any) -> tuple[Any, Any, Any]:
    """ENU metres (east, north, up) of WGS84 points (ellipsoidal heights), vectorised."""
    return pymap3d.geodetic2enu(
        lat_deg, lon_deg, h_ellipsoid_m, origin.lat_deg, origin.lon_deg, origin.h_ellipsoid_m
    )


def geodetic_of(origin: Origin, east: Any, north: Any, up: Any) -> tuple[Any, Any, Any]:
    """WGS84 (latitude, longitude, ellipsoidal height) of ENU points, vectorised."""
    return pymap3d.enu2geodetic(
        east, north, up, origin.lat_deg, origin.lon_deg, origin.h_ellipsoid_m
    )


def bearing_distance(east: float, north: float) -> tuple[float, float]:
    """Compass bearing (deg, [0, 360)) and horizontal distance (m) of an ENU offset."""
    bearing = math.degrees(math.atan2(east, north)) % 360.0
    return (0.0 if bearing >= 360.0 - 1e-9 else bearing), math.hypot(east, north)


def undulation_m(lat_deg: float, lon_deg: float, datum: VerticalDatum) -> float:
    """N = h - H of ``datum`` at a point (0 for the ellipsoid); raises GeoidUnavailable."""
    if datum == "ellipsoid":
        return 0.0
    return float(geoid.undulation_m(lat_deg, lon_deg, GEOID_MODELS[datum])[0])


def ellipsoidal_m(lat_deg: float, lon_deg: float, height: AbsoluteHeight) -> float:
    """The ellipsoidal height of ``height`` at a point; raises GeoidUnavailable."""
    return height.value_m + undulation_m(lat_deg, lon_deg, height.datum)


def in_datum(
    lat_deg: float, lon_deg: float, height: AbsoluteHeight, datum: VerticalDatum
) -> AbsoluteHeight:
    """``height`` measured from ``datum`` instead; raises GeoidUnavailable."""
    if datum == height.datum:
        return height
    h = ellipsoidal_m(lat_deg, lon_deg, height)
    return AbsoluteHeight(h - undulation_m(lat_deg, lon_deg, datum), datum)


def horizontal_enu(origin: Origin, lat_deg: Any, lon_deg: Any) -> tuple[np.ndarray, np.ndarray]:
    """East and north (m) of WGS84 points, taken at the origin's height."""
    h = np.full_like(np.asarray(lat_deg, dtype=float), origin.h_ellipsoid_m)
    east, north, _ = enu_of(origin, lat_deg, lon_deg, h)
    return np.asarray(east, dtype=float), np.asarray(north, dtype=float)
