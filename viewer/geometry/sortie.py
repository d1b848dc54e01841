"""A sortie as geometry in the viewer's site frame: the fire line, the drops, bases, routes.

A sortie is given on WGS84 (its fire line, drop targets and bases) and holds its own
local frame: ENU about the line's first position at 0 m (``Sortie.origin``), the
terrain the plane ``z = r . (x, y)`` through it. The viewer's site frame is ENU about
the site origin of its controls (``site_lat_deg``, ``site_lon_deg``, ``site_alt_m``).
Every point is placed on the sortie's plane in the sortie's frame first (a drop plan's
positions are ENU about its target), then carried to the site frame through WGS84
(pymap3d), so the drawing stays right wherever the site origin stands (it moves to a
drop's target when that drop is opened in the plan view).

A vehicle's route is, per trip, its base, the drop plan's start, its release, its end,
and the base again: the legs of the sortie's timeline (docs/sorties.md). Drops whose plan
is not optimal are not flown, so no route passes them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pymap3d

import schemas
from viewer.geometry.terrain import FloatArray, gradient

Color = tuple[int, int, int]

LINE_COLOR: Color = (230, 80, 0)
"""The fire line: deep orange, the colour of the fire zone."""
BASE_COLOR: Color = (40, 40, 40)
DROP_COLORS: dict[str, Color] = {
    "optimal": (30, 150, 60),
    "pending": (150, 150, 150),
}
"""A drop's marker by its status; any other status (infeasible, failed, ...) is
:data:`UNPLANNED_COLOR`."""
UNPLANNED_COLOR: Color = (210, 20, 20)
VEHICLE_COLORS: tuple[Color, ...] = (
    (31, 119, 180),
    (255, 127, 14),
    (148, 103, 189),
    (23, 190, 207),
    (140, 86, 75),
    (227, 119, 194),
)
"""One colour per vehicle, in the request's order (the stage colours are the plan's)."""


@dataclass(frozen=True)
class SiteOrigin:
    """The viewer's site frame: ENU about this WGS84 point (ellipsoidal height)."""

    lat_deg: float
    lon_deg: float
    alt_m: float = 0.0


@dataclass(frozen=True)
class DropMark:
    """One drop's marker: its number (the sortie's index), place and status."""

    index: int
    vehicle: str
    position_m: FloatArray
    status: str
    reason: str | None
    color: Color

    @property
    def planned(self) -> bool:
        return self.status == "optimal"

    @property
    def label(self) -> str:
        """The number, and for a drop that was not planned its status."""
        return str(self.index) if self.planned else f"{self.index} ✕ {self.status}"


@dataclass(frozen=True)
class Route:
    """One vehicle's route: (m, 2, 3) segments, base -> start -> release -> end -> base."""

    vehicle: str
    color: Color
    segments: FloatArray
    base_m: FloatArray


@dataclass(frozen=True)
class SortieGeometry:
    line_m: FloatArray
    """(n, 3) the fire line's vertices on the terrain."""
    drops: tuple[DropMark, ...]
    routes: tuple[Route, ...]
    bases: tuple[tuple[str, FloatArray], ...]
    """Each distinct base: the names of the vehicles there, its point on the terrain."""

    def extent(self) -> tuple[FloatArray, FloatArray]:
        """The (3,) lowest and highest corners of everything drawn."""
        points = [self.line_m, *(d.position_m[None] for d in self.drops)]
        points += [p[None] for _, p in self.bases]
        points += [r.segments.reshape(-1, 3) for r in self.routes if len(r.segments)]
        stacked = np.concatenate(points)
        return stacked.min(axis=0), stacked.max(axis=0)


def drop_color(status: str) -> Color:
    return DROP_COLORS.get(status, UNPLANNED_COLOR)


def vehicle_color(order: int) -> Color:
    return VEHICLE_COLORS[order % len(VEHICLE_COLORS)]


class SortieFrame:
    """The sortie's local frame (ENU about its origin at 0 m, the terrain plane through
    it) and the way from it to the viewer's site frame."""

    def __init__(self, sortie: schemas.Sortie, site: SiteOrigin) -> None:
        self._lat0, self._lon0 = sortie.origin.lat_deg, sortie.origin.lon_deg
        terrain = sortie.request.environment.terrain
        self.r = gradient(terrain.grade_percent, terrain.uphill_bearing_deg)
        self._site = site

    def local_xy(self, lat_deg: Any, lon_deg: Any) -> FloatArray:
        """(n, 2) east, north of WGS84 positions in the sortie's frame."""
        east, north, _ = pymap3d.geodetic2enu(
            np.asarray(lat_deg, float), np.asarray(lon_deg, float), 0.0, self._lat0, self._lon0, 0.0
        )
        return np.column_stack([np.atleast_1d(east), np.atleast_1d(north)])

    def on_ground(self, xy: FloatArray) -> FloatArray:
        """(n, 3) local points on the sortie's terrain plane."""
        xy = np.atleast_2d(xy)
        return np.column_stack([xy, xy @ self.r])

    def to_site(self, local_m: FloatArray) -> FloatArray:
        """(..., 3) points of the sortie's frame in the site frame."""
        points = np.asarray(local_m, dtype=float)
        flat = points.reshape(-1, 3)
        lat, lon, alt = pymap3d.enu2geodetic(
            flat[:, 0], flat[:, 1], flat[:, 2], self._lat0, self._lon0, 0.0
        )
        site = self._site
        east, north, up = pymap3d.geodetic2enu(
            lat, lon, alt, site.lat_deg, site.lon_deg, site.alt_m
        )
        return np.column_stack([east, north, up]).reshape(points.shape)


def _route(
    frame: SortieFrame,
    sortie: schemas.Sortie,
    order: int,
    plans: dict[str, schemas.Plan],
) -> Route:
    vehicle = sortie.request.vehicles[order]
    base = frame.on_ground(frame.local_xy(vehicle.base.lat_deg, vehicle.base.lon_deg))[0]
    mine = sorted((d for d in sortie.drops if d.vehicle == vehicle.name), key=lambda d: d.trip)
    segments = []
    for drop in mine:
        plan = plans.get(drop.plan_id or "")
        if drop.status != "optimal" or plan is None or not plan.trajectory:
            continue
        target = frame.on_ground(frame.local_xy(drop.target.lat_deg, drop.target.lon_deg))[0]
        start = target + np.asarray(plan.trajectory[0].position_m)
        end = target + np.asarray(plan.trajectory[-1].position_m)
        stops = [base, start]
        if plan.release is not None:
            stops.append(target + np.asarray(plan.release.position_m))
        stops += [end, base]
        segments += [(a, b) for a, b in zip(stops[:-1], stops[1:], strict=True)]
    local = np.asarray(segments, dtype=float).reshape(-1, 2, 3)
    return Route(vehicle.name, vehicle_color(order), frame.to_site(local), frame.to_site(base))


def sortie_geometry(
    sortie: schemas.Sortie, plans: dict[str, schemas.Plan], site: SiteOrigin
) -> SortieGeometry:
    """``sortie`` in the site frame about ``site``; ``plans`` are its drops' plans by id
    (a drop whose plan is missing is marked but routed nowhere)."""
    frame = SortieFrame(sortie, site)
    line = sortie.request.fire_line
    ring = line.coordinates[0] if isinstance(line, schemas.PolygonGeometry) else line.coordinates
    lonlat = np.array([p[:2] for p in ring], dtype=float)
    line_m = frame.to_site(frame.on_ground(frame.local_xy(lonlat[:, 1], lonlat[:, 0])))
    drops = []
    for drop in sortie.drops:
        xy = frame.local_xy(drop.target.lat_deg, drop.target.lon_deg)
        point = frame.to_site(frame.on_ground(xy))[0]
        drops.append(
            DropMark(
                drop.index, drop.vehicle, point, drop.status, drop.reason, drop_color(drop.status)
            )
        )
    routes = tuple(_route(frame, sortie, k, plans) for k in range(len(sortie.request.vehicles)))
    bases: dict[tuple[float, float], list[str]] = {}
    for vehicle in sortie.request.vehicles:
        bases.setdefault((vehicle.base.lat_deg, vehicle.base.lon_deg), []).append(vehicle.name)
    placed = tuple(
        (", ".join(names), frame.to_site(frame.on_ground(frame.local_xy(lat, lon)))[0])
        for (lat, lon), names in bases.items()
    )
    return SortieGeometry(line_m, tuple(drops), routes, placed)


def ground_patch(
    geometry: SortieGeometry, r: FloatArray, margin_m: float = 40.0
) -> tuple[FloatArray, FloatArray]:
    """Vertices (4, 3) and faces (2, 3) of the site's terrain plane under the whole sortie,
    ``margin_m`` beyond it, a few centimetres low so the lines on it are not hidden."""
    low, high = geometry.extent()
    x0, y0 = low[:2] - margin_m
    x1, y1 = high[:2] + margin_m
    xy = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    vertices = np.column_stack([xy, xy @ r - 0.05])
    return vertices, np.array([[0, 1, 2], [0, 2, 3]])


def polyline_segments(points: FloatArray) -> FloatArray:
    """(n - 1, 2, 3) segments joining (n, 3) points in order."""
    return np.stack([points[:-1], points[1:]], axis=1)


def overview(geometry: SortieGeometry) -> tuple[FloatArray, FloatArray]:
    """A camera (position, look_at) that sees the whole sortie from the south-west, above."""
    low, high = geometry.extent()
    center = (low + high) / 2.0
    size = max(float(np.linalg.norm(high[:2] - low[:2])), 50.0)
    return center + np.array([-0.45, -0.75, 0.7]) * size, center
