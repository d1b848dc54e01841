"""An obstacles GeoJSON (``schemas.Obstacles``, WGS84) placed on the site's ground in ENU.

As the planner places them (``planner.airspace.obstacles``, which the service runs on
every plan and whose refusals the plan's answer carries): a prism's top is the highest
ground under its polygon (its outline every metre and a grid over its inside) plus its
``height_m``; a wire's vertices stand ``height_m`` above the ground under each; a no-fly
zone is its polygon. Names are the feature's ``name``, ``id`` or ``feature N``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pymap3d

import schemas
from viewer.geometry.site.graticule import GeoOrigin
from viewer.geometry.site.ground import FloatArray

Heights = Callable[[FloatArray, FloatArray], FloatArray]
GROUND_SAMPLES = 4096
"""About this many ground samples under one polygon, as the planner takes."""


@dataclass(frozen=True)
class Prism:
    """A polygon obstacle: its ENU ring (N, 2, closed) and its top (m, ENU up)."""

    name: str
    ring: FloatArray
    top_m: float


@dataclass(frozen=True)
class Wire:
    """A power line: its ENU vertices (N, 3) and the radius to keep clear of."""

    name: str
    points_m: FloatArray
    radius_m: float


@dataclass(frozen=True)
class NoFly:
    """A polygon the path may not cross at any height: its ENU ring (N, 2, closed)."""

    name: str
    ring: FloatArray


@dataclass(frozen=True)
class Placed:
    """The obstacles of a collection in ENU, by kind, in the collection's order."""

    prisms: list[Prism] = field(default_factory=list)
    wires: list[Wire] = field(default_factory=list)
    no_fly: list[NoFly] = field(default_factory=list)


def _enu(coordinates: list[list[float]], origin: GeoOrigin) -> FloatArray:
    lon = np.array([p[0] for p in coordinates])
    lat = np.array([p[1] for p in coordinates])
    h = np.full_like(lat, origin.h_ellipsoid_m)
    e, n, _ = pymap3d.geodetic2enu(
        lat, lon, h, origin.lat_deg, origin.lon_deg, origin.h_ellipsoid_m
    )
    return np.column_stack([e, n])


def highest_ground(ring: FloatArray, ground: Heights) -> float:
    """The highest ground under a polygon (module docstring); NaN-free where it has data."""
    import shapely

    polygon = shapely.Polygon(ring)
    west, south, east, north = polygon.bounds
    step = max(1.0, float(np.sqrt((east - west) * (north - south) / GROUND_SAMPLES)))
    e, n = np.meshgrid(np.arange(west, east + step, step), np.arange(south, north + step, step))
    inside = shapely.contains_xy(polygon, e, n)
    edge_e, edge_n = np.asarray(polygon.exterior.segmentize(step).coords).T
    heights = ground(np.append(e[inside], edge_e), np.append(n[inside], edge_n))
    return float(np.nanmax(heights)) if np.isfinite(heights).any() else 0.0


def place(obstacles: schemas.Obstacles, origin: GeoOrigin, ground: Heights) -> Placed:
    """Every feature of ``obstacles`` on the ground about ``origin``."""
    placed = Placed()
    for i, feature in enumerate(obstacles.features):
        name = feature.properties.name or feature.id or f"feature {i}"
        kind, geometry = feature.properties.kind, feature.geometry
        if isinstance(geometry, schemas.LineStringGeometry):
            plane = _enu(geometry.coordinates, origin)
            height = float(feature.properties.height_m or 0.0)
            up = np.nan_to_num(ground(plane[:, 0], plane[:, 1])) + height
            radius = float(feature.properties.radius_m or 0.0)
            placed.wires.append(Wire(name, np.column_stack([plane, up]), radius))
            continue
        assert isinstance(geometry, schemas.PolygonGeometry)
        ring = _enu(geometry.coordinates[0], origin)
        if kind == "no_fly":
            placed.no_fly.append(NoFly(name, ring))
        else:
            top = highest_ground(ring, ground) + float(feature.properties.height_m or 0.0)
            placed.prisms.append(Prism(name, ring, top))
    return placed
