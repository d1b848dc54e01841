"""The fire line in a local metric frame: its checks, its length, its points and normals.

The frame is the planner's ENU (``planner.terrain.coordinates``, pymap3d) about the
line's first position on the WGS84 ellipsoid: x east, y north, metres. A Polygon is
held along its exterior ring, in the ring's direction. Looking along the line, the
left normal of a segment with unit tangent (e, n) is (-n, e), the right normal (n, -e).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import schemas
from planner.terrain.coordinates import Origin, enu_of, geodetic_of
from sortie.errors import SortieInputError

LOC = "fire_line.coordinates"
MAX_VERTICES = 2000
"""Positions a fire line may have: the self-crossing check compares every pair of segments."""
MIN_LENGTH_M = 1.0


@dataclass(frozen=True)
class LocalLine:
    """The line's vertices in the local frame, (n, 2) metres east and north."""

    origin: Origin
    points: np.ndarray
    closed: bool

    @property
    def arcs(self) -> np.ndarray:
        """The arc length at each vertex, from the first."""
        steps = np.linalg.norm(np.diff(self.points, axis=0), axis=1)
        return np.concatenate([[0.0], np.cumsum(steps)])

    @property
    def length_m(self) -> float:
        return float(self.arcs[-1])

    def at(self, arc_m: float) -> tuple[np.ndarray, np.ndarray]:
        """The point at ``arc_m`` along the line and the unit tangent of its segment (a
        point on a vertex belongs to the segment that starts there)."""
        arcs = self.arcs
        k = int(np.clip(np.searchsorted(arcs, arc_m, side="right") - 1, 0, len(arcs) - 2))
        a, b = self.points[k], self.points[k + 1]
        tangent = (b - a) / np.linalg.norm(b - a)
        return a + tangent * (arc_m - arcs[k]), tangent

    def to_geodetic(self, xy: np.ndarray) -> np.ndarray:
        """(n, 2) local points as (n, 2) [lat_deg, lon_deg]."""
        xy = np.atleast_2d(xy)
        lat, lon, _ = geodetic_of(self.origin, xy[:, 0], xy[:, 1], np.zeros(len(xy)))
        return np.column_stack([lat, lon])

    def to_local(self, lat_deg: float, lon_deg: float) -> np.ndarray:
        east, north, _ = enu_of(self.origin, lat_deg, lon_deg, 0.0)
        return np.array([float(east), float(north)])


def normal(tangent: np.ndarray, side: str) -> np.ndarray:
    """The unit normal towards ``side`` ("left" or "right") of a unit tangent (e, n)."""
    left = np.array([-tangent[1], tangent[0]])
    return left if side == "left" else -left


def _positions(fire_line: schemas.LineStringGeometry | schemas.PolygonGeometry) -> list:
    if isinstance(fire_line, schemas.PolygonGeometry):
        ring = fire_line.coordinates[0]
        if len(ring) < 4 or ring[0][:2] != ring[-1][:2]:
            raise SortieInputError(
                LOC,
                "a perimeter's ring must be closed (its last position repeats its first) and "
                "hold at least four positions",
                len(ring),
                4,
            )
        return ring
    return fire_line.coordinates


def local_line(fire_line: schemas.LineStringGeometry | schemas.PolygonGeometry) -> LocalLine:
    """The line in the local frame; raises :class:`SortieInputError` for a line that cannot
    be held: positions out of range, fewer than two distinct ones, too many, or crossing."""
    positions = _positions(fire_line)
    if len(positions) > MAX_VERTICES:
        raise SortieInputError(
            LOC,
            f"has {len(positions)} positions; simplify it to {MAX_VERTICES}",
            None,
            MAX_VERTICES,
        )
    lonlat = np.array([p[:2] for p in positions], dtype=float)
    bad = np.flatnonzero((np.abs(lonlat[:, 0]) > 180.0) | (np.abs(lonlat[:, 1]) > 90.0))
    if len(bad):
        lon, lat = lonlat[bad[0]]
        raise SortieInputError(
            f"{LOC}",
            f"position {bad[0]} is [{lon:g}, {lat:g}]: positions are [longitude, latitude] in "
            "degrees (GeoJSON's order), longitude within +-180, latitude within +-90",
        )
    origin = Origin(float(lonlat[0, 1]), float(lonlat[0, 0]))
    east, north, _ = enu_of(origin, lonlat[:, 1], lonlat[:, 0], np.zeros(len(lonlat)))
    points = np.column_stack([east, north])
    keep = np.concatenate([[True], np.linalg.norm(np.diff(points, axis=0), axis=1) > 1e-6])
    points = points[keep]
    line = LocalLine(origin, points, isinstance(fire_line, schemas.PolygonGeometry))
    if len(points) < 2 or line.length_m < MIN_LENGTH_M:
        raise SortieInputError(
            LOC,
            f"needs at least two distinct positions {MIN_LENGTH_M:g} m apart or more (a line "
            f"of {line.length_m:.2f} m has no direction to hold a side of)",
            len(points),
            2,
        )
    _check_crossing(line)
    return line


def _check_crossing(line: LocalLine) -> None:
    """Refuse a line whose segments cross or touch, but for neighbours (and, in a closed
    ring, the last and the first, which share its closing vertex)."""
    a, b = line.points[:-1], line.points[1:]
    n = len(a)
    for i in range(n - 2):
        j = np.arange(i + 2, n)
        if line.closed and i == 0:
            j = j[j != n - 1]
        if not len(j):
            continue
        hits = _intersect(a[i], b[i], a[j], b[j])
        if hits.any():
            k = int(j[np.argmax(hits)])
            raise SortieInputError(
                LOC,
                f"crosses itself: segment {i} (positions {i}-{i + 1}) meets segment {k} "
                f"(positions {k}-{k + 1}). Give a line or perimeter that does not cross itself, "
                "or split it into two sorties",
                i,
            )


def _intersect(p: np.ndarray, q: np.ndarray, r: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Whether segment p-q meets each segment r-s (vectorised over r, s), touching included."""

    def orient(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
        d = (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (
            c[..., 0] - a[..., 0]
        )
        return np.sign(np.where(np.abs(d) < 1e-9, 0.0, d))

    def on(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        return np.all((c >= lo - 1e-9) & (c <= hi + 1e-9), axis=-1)

    p, q = np.broadcast_to(p, r.shape), np.broadcast_to(q, r.shape)
    o1, o2, o3, o4 = orient(p, q, r), orient(p, q, s), orient(r, s, p), orient(r, s, q)
    proper = (o1 * o2 < 0) & (o3 * o4 < 0)
    touch = (
        ((o1 == 0) & on(p, q, r))
        | ((o2 == 0) & on(p, q, s))
        | ((o3 == 0) & on(r, s, p))
        | ((o4 == 0) & on(r, s, q))
    )
    return proper | touch
