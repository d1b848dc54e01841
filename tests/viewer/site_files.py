"""A site for the viewer's tests: a synthetic DEM (tests/dem_files.py) and obstacles on it."""

from __future__ import annotations

import json

import numpy as np
import pymap3d
from dem_files import LAT0, LON0, site_tiff


def hill(east, north):
    """A round hill 25 m high, 150 m north-west of the target, on a gentle slope."""
    e, n = np.asarray(east, dtype=float), np.asarray(north, dtype=float)
    return 25.0 * np.exp(-((e + 110.0) ** 2 + (n - 110.0) ** 2) / 80.0**2) + 0.03 * n


def dem_tiff() -> bytes:
    """The hill as a UTM GeoTIFF, 10 m pixels over 800 m about (LAT0, LON0)."""
    return site_tiff(hill, half_m=400.0, step_m=10.0)


def lonlat(east: float, north: float) -> list[float]:
    lat, lon, _ = pymap3d.enu2geodetic(east, north, 0.0, LAT0, LON0, 0.0)
    return [round(float(lon), 8), round(float(lat), 8)]


def ring(points: list[tuple[float, float]]) -> list[list[list[float]]]:
    return [[lonlat(e, n) for e, n in [*points, points[0]]]]


def obstacles_geojson() -> dict:
    """A barn east of the target, a power line north of it, a no-fly square to the west."""
    return {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "geometry": {
                    "type": "Polygon",
                    "coordinates": ring([(40, -10), (60, -10), (60, 10), (40, 10)]),
                },
                "properties": {"kind": "obstacle", "height_m": 8.0, "name": "barn"},
            },
            {
                "type": "Feature",
                "geometry": {
                    "type": "LineString",
                    "coordinates": [lonlat(-150, 60), lonlat(150, 60)],
                },
                "properties": {
                    "kind": "power_line",
                    "height_m": 15.0,
                    "radius_m": 3.0,
                    "name": "22 kV line",
                },
            },
            {
                "type": "Feature",
                "geometry": {
                    "type": "Polygon",
                    "coordinates": ring([(-200, -50), (-120, -50), (-120, 30), (-200, 30)]),
                },
                "properties": {"kind": "no_fly", "name": "farm"},
            },
        ],
    }


def obstacles_bytes() -> bytes:
    return json.dumps(obstacles_geojson()).encode()
