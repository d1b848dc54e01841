"""Obstacles and keep-out zones: a request's GeoJSON (WGS84) as checked ENU geometry.

:func:`obstacles_in_enu` turns a ``schemas.Obstacles`` FeatureCollection
into :class:`SiteObstacles`: tree lines and buildings as prisms (a polygon
and the height of its top), power lines as wires (a polyline in 3D and a
radius), no-fly zones as polygons the path may not cross at any height, each
named (its ``name``, its ``id`` or ``feature N``) so a plan can say which
binds. Heights are above the ground: ``ground(east, north)`` (a DEM's
:class:`~planner.terrain.surface.Surface`, or level ground at the target
when there is none) raises a prism's top to the highest ground under it
plus its height, and each wire vertex to its ground plus the wire's height
(the radius holds the sag between pylons).

What the schema cannot see is refused here by name, as an
:class:`~planner.terrain.errors.ObstacleError`: a self-intersecting polygon
(with where), a polygon of no area, and an obstacle at the target (the
payload must reach the target's ground, so no obstacle may stand within
:data:`TARGET_CLEARANCE_M` of it, nor a no-fly zone cover it).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

import schemas
from planner.terrain.coordinates import Origin, horizontal_enu
from planner.terrain.errors import ObstacleError

TARGET_CLEARANCE_M = 2.0
"""No obstacle within this horizontal distance of the target (a wire: of its radius)."""

Ground = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Prism:
    """A polygon obstacle from the ground to ``top_m`` (ENU up): trees, a building."""

    name: str
    polygon: Any  # shapely.Polygon in ENU metres
    top_m: float


@dataclass(frozen=True)
class Wire:
    """A power line: a 3D polyline (ENU, N x 3) and the radius to keep clear of."""

    name: str
    points_m: np.ndarray
    radius_m: float


@dataclass(frozen=True)
class NoFly:
    """A polygon the path may not cross at any height."""

    name: str
    polygon: Any  # shapely.Polygon in ENU metres


@dataclass(frozen=True)
class SiteObstacles:
    prisms: tuple[Prism, ...] = ()
    wires: tuple[Wire, ...] = ()
    no_fly: tuple[NoFly, ...] = ()
    names: tuple[str, ...] = ()
    """Every feature's name, in the collection's order (a plan names those that bind)."""

    def __len__(self) -> int:
        return len(self.prisms) + len(self.wires) + len(self.no_fly)


def _level(east: np.ndarray, north: np.ndarray) -> np.ndarray:
    return np.zeros_like(np.asarray(east, dtype=float))


def obstacles_in_enu(
    collection: schemas.Obstacles | Mapping[str, Any],
    origin: Origin,
    ground: Ground | None = None,
    loc: str = "environment.obstacles",
) -> SiteObstacles:
    """The obstacles of ``collection`` in the ENU frame about ``origin``; raises
    :class:`ObstacleError` naming the feature (``loc.features.N``)."""
    if not isinstance(collection, schemas.Obstacles):
        collection = schemas.Obstacles.model_validate(collection)
    ground = ground or _level
    prisms, wires, no_fly, names = [], [], [], []
    for i, feature in enumerate(collection.features):
        where = f"{loc}.features.{i}"
        name = feature.properties.name or feature.id or f"feature {i}"
        names.append(name)
        kind = feature.properties.kind
        if kind == "power_line":
            wires.append(_wire(feature, origin, ground, name, where))
            continue
        polygon = _polygon(feature, origin, where)
        _clear_of_target(polygon.boundary.distance(_origin_point()), polygon, name, where)
        if kind == "no_fly":
            no_fly.append(NoFly(name, polygon))
        else:
            assert feature.properties.height_m is not None
            top = _highest_ground(polygon, ground) + feature.properties.height_m
            prisms.append(Prism(name, polygon, top))
    return SiteObstacles(tuple(prisms), tuple(wires), tuple(no_fly), tuple(names))


def _origin_point():
    import shapely

    return shapely.Point(0.0, 0.0)


def _enu_ring(ring: list[list[float]], origin: Origin) -> np.ndarray:
    lon = np.array([p[0] for p in ring])
    lat = np.array([p[1] for p in ring])
    east, north = horizontal_enu(origin, lat, lon)
    return np.column_stack((east, north))


def _polygon(feature: schemas.ObstacleFeature, origin: Origin, where: str) -> Any:
    import shapely
    from shapely.validation import explain_validity

    assert isinstance(feature.geometry, schemas.PolygonGeometry)
    rings = [_enu_ring(ring, origin) for ring in feature.geometry.coordinates]
    polygon = shapely.Polygon(rings[0], rings[1:])
    if not polygon.is_valid:
        reason = explain_validity(polygon)
        raise ObstacleError(
            where,
            f"is not a simple polygon ({_in_metres(reason)}): its edges cross or touch; "
            "redraw it so no two edges meet but at their shared corners",
        )
    if polygon.area < 1e-3:
        raise ObstacleError(where, "has no area: give at least three distinct corners")
    return polygon


def _in_metres(reason: str) -> str:
    """shapely's explanation, its ENU coordinates said as metres from the target."""
    if "[" not in reason:
        return reason
    head, _, rest = reason.partition("[")
    try:
        east, north = (float(v) for v in rest.rstrip("]").split()[:2])
    except ValueError:
        return reason
    return f"{head.strip()} {east:.1f} m east, {north:.1f} m north of the target"


def _clear_of_target(distance_m: float, polygon: Any, name: str, where: str) -> None:
    if polygon.contains(_origin_point()) or distance_m < TARGET_CLEARANCE_M:
        raise ObstacleError(
            where,
            f"{name} is at the target ({distance_m:.1f} m from it, inside or within "
            f"{TARGET_CLEARANCE_M:g} m): the payload must reach the target's ground; move "
            "the target or leave the obstacle out",
            round(distance_m, 2),
            TARGET_CLEARANCE_M,
        )


GROUND_SAMPLES = 4096
"""At most about this many ground samples under one polygon (a 1 m grid, coarser if large)."""


def _highest_ground(polygon: Any, ground: Ground) -> float:
    """The highest ground under a polygon (m, ENU up): its outline every metre and a grid
    over its inside, so a crest that crosses it is found."""
    import shapely

    west, south, east, north = polygon.bounds
    step = max(1.0, float(np.sqrt((east - west) * (north - south) / GROUND_SAMPLES)))
    e, n = np.meshgrid(np.arange(west, east + step, step), np.arange(south, north + step, step))
    inside = shapely.contains_xy(polygon, e, n)
    outline = polygon.exterior.segmentize(step)
    edge_e, edge_n = np.asarray(outline.coords).T
    heights = ground(np.append(e[inside], edge_e), np.append(n[inside], edge_n))
    return float(np.nanmax(heights))


def _wire(feature, origin: Origin, ground: Ground, name: str, where: str) -> Wire:
    import shapely

    assert isinstance(feature.geometry, schemas.LineStringGeometry)
    plane = _enu_ring(feature.geometry.coordinates, origin)
    line = shapely.LineString(plane)
    radius = float(feature.properties.radius_m)
    distance = line.distance(_origin_point())
    if distance < radius + TARGET_CLEARANCE_M:
        raise ObstacleError(
            where,
            f"{name} passes {distance:.1f} m from the target; a power line must pass at least "
            f"its radius plus {TARGET_CLEARANCE_M:g} m ({radius + TARGET_CLEARANCE_M:g} m) "
            "from it: move the target",
            round(distance, 2),
            radius + TARGET_CLEARANCE_M,
        )
    up = ground(plane[:, 0], plane[:, 1]) + float(feature.properties.height_m)
    return Wire(name, np.column_stack((plane, up)), radius)
