"""A WGS84 graticule on the ground: lines of constant latitude and of constant longitude.

Each line is sampled along the other coordinate, each sample taken into the ENU frame
about the target (pymap3d, on the ellipsoid at the target's height) and laid on the
ground ``lift_m`` above it; samples off the grid are dropped, so a line ends at the
DEM's edge. The step is a round fraction of a degree giving a few lines across.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymap3d

from viewer.geometry.site.ground import FloatArray, Ground

ROUND_STEPS_DEG = (0.0001, 0.0002, 0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5)


@dataclass(frozen=True)
class GeoOrigin:
    """The ENU frame's origin: the target's ground, WGS84 (ellipsoidal height)."""

    lat_deg: float
    lon_deg: float
    h_ellipsoid_m: float = 0.0


@dataclass(frozen=True)
class GraticuleLine:
    """One line: constant ``lat`` or ``lon`` at ``value_deg``, as (N, 2, 3) segments."""

    axis: str
    value_deg: float
    segments: FloatArray

    @property
    def label(self) -> str:
        hemi = ("N", "S") if self.axis == "lat" else ("E", "W")
        return f"{abs(self.value_deg):.4f}°{hemi[0] if self.value_deg >= 0 else hemi[1]}"


def geodetic_box(ground: Ground, origin: GeoOrigin) -> tuple[float, float, float, float]:
    """(south, north, west, east) degrees of the grid's four corners."""
    e = np.array([ground.east_m[0], ground.east_m[-1]] * 2)
    n = np.repeat([ground.north_m[0], ground.north_m[-1]], 2)
    lat, lon, _ = pymap3d.enu2geodetic(e, n, 0.0 * e, *_origin(origin))
    return float(lat.min()), float(lat.max()), float(lon.min()), float(lon.max())


def graticule_step(span_deg: float, lines: int = 6) -> float:
    """The smallest round step giving at most ``lines`` lines over ``span_deg``."""
    for step in ROUND_STEPS_DEG:
        if span_deg / step <= lines:
            return step
    return ROUND_STEPS_DEG[-1]


def graticule(
    ground: Ground, origin: GeoOrigin, lines: int = 6, samples: int = 60, lift_m: float = 0.5
) -> list[GraticuleLine]:
    """The graticule over the grid (module docstring), latitudes first."""
    south, north, west, east = geodetic_box(ground, origin)
    out = []
    for axis, low, high, other in (
        ("lat", south, north, (west, east)),
        ("lon", west, east, (south, north)),
    ):
        step = graticule_step(max(high - low, 1e-9), lines)
        along = np.linspace(other[0], other[1], samples)
        for value in np.arange(math.ceil(low / step), math.floor(high / step) + 1) * step:
            lat, lon = (
                (np.full_like(along, value), along)
                if axis == "lat"
                else (along, np.full_like(along, value))
            )
            segments = _on_ground(ground, origin, lat, lon, lift_m)
            if len(segments):
                out.append(GraticuleLine(axis, round(float(value), 10), segments))
    return out


def _on_ground(
    ground: Ground, origin: GeoOrigin, lat: FloatArray, lon: FloatArray, lift_m: float
) -> FloatArray:
    e, n, _ = pymap3d.geodetic2enu(
        lat, lon, np.full_like(lat, origin.h_ellipsoid_m), *_origin(origin)
    )
    z = ground.height(e, n) + lift_m
    points = np.stack([e, n, z], axis=-1)
    keep = np.isfinite(z[:-1]) & np.isfinite(z[1:])
    return np.stack([points[:-1], points[1:]], axis=1)[keep]


def _origin(origin: GeoOrigin) -> tuple[float, float, float]:
    return origin.lat_deg, origin.lon_deg, origin.h_ellipsoid_m
