"""Signed distances to obstacles: smooth ones for the solver, exact ones for the verifier.

A constraint row "at every node, clear by a margin" reads
``smooth_clearance_m(obstacle, east, north, up) >= margin``. The smooth
distance is built from CasADi operations, so it takes numbers or symbols
alike, and wherever it is positive it is at most the exact one (a row it
satisfies is satisfied):

- a prism (and a no-fly zone, a prism without a top): the polygon is cut
  into triangles (constrained Delaunay); outside a triangle its distance is
  the distance to its nearest edge, inside the largest of its half-plane
  distances (negative), and the prism's is the smallest over triangles.
  Each min is a soft min (log-sum-exp, below the hard min by at most
  ln(n)/k, :data:`SHARPNESS_PER_M` = k). Above the prism the distance is the
  height over its top, combined with the horizontal one as the Euclidean
  distance to the top's edge. Inside, the distance is negative but shallower
  than the exact one (a triangle's inner edges are nearer than the
  polygon's): a row ``d >= margin > 0`` is refused there all the same;
- a wire: the distance to each 3D segment (its nearest point clamped to the
  segment), smoothed by ``sqrt(d^2 + eps^2) - eps``, minus the radius, the
  soft min over segments.

:func:`exact_clearance_m` is the verifier's: numpy and shapely on many
points, exact to rounding.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

import casadi as ca
import numpy as np

from planner.airspace.obstacles import NoFly, Prism, Wire

SHARPNESS_PER_M = 4.0
"""k of the log-sum-exp: the smooth distance is within ln(n)/k of the hard one (n terms)."""
WIRE_EPS_M = 0.05
"""The smoothing of a wire's distance at the wire itself."""
NO_TOP_M = 1e5
"""A no-fly zone's top: no vehicle flies over it."""

Obstacle = Prism | Wire | NoFly


def _soft_min(values: list[Any], k: float) -> Any:
    """A smooth min at most the min (the soft min of log-sum-exp is below it by nature)."""
    if len(values) == 1:
        return values[0]
    stacked = ca.vertcat(*values)
    low = ca.mmin(stacked)
    return low - ca.log(ca.sum1(ca.exp(-k * (stacked - low)))) / k


def _triangles(polygon: Any) -> list[np.ndarray]:
    """The polygon as counter-clockwise triangles (3 x 2 corner arrays)."""
    import shapely

    pieces = shapely.constrained_delaunay_triangles(polygon).geoms
    out = []
    for triangle in pieces:
        corners = np.asarray(triangle.exterior.coords)[:3]
        a, b, c = corners
        if (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) < 0:
            corners = corners[::-1]
        out.append(corners)
    return out


def _segment_distance_2d(a: np.ndarray, b: np.ndarray, east: Any, north: Any) -> Any:
    ab = b - a
    t = ca.fmin(ca.fmax(((east - a[0]) * ab[0] + (north - a[1]) * ab[1]) / float(ab @ ab), 0), 1)
    de, dn = east - (a[0] + t * ab[0]), north - (a[1] + t * ab[1])
    return ca.sqrt(de * de + dn * dn + WIRE_EPS_M**2) - WIRE_EPS_M


def _horizontal(triangles: list[np.ndarray], east: Any, north: Any, k: float) -> Any:
    """The horizontal signed distance (negative inside) to a union of triangles: inside a
    triangle the largest of its half-plane distances, outside the soft min of the distances
    to its edges; then the soft min over triangles."""
    per_triangle = []
    for corners in triangles:
        sides, edges = [], []
        for a, b in zip(corners, np.roll(corners, -1, axis=0), strict=True):
            edge = b - a
            outward = np.array([edge[1], -edge[0]]) / np.hypot(*edge)  # right of a CCW edge
            sides.append(outward[0] * (east - a[0]) + outward[1] * (north - a[1]))
            edges.append(_segment_distance_2d(a, b, east, north))
        inside = ca.mmax(ca.vertcat(*sides))
        per_triangle.append(ca.if_else(inside > 0, _soft_min(edges, k), inside))
    return _soft_min(per_triangle, k)


def over_top(horizontal: Any, height_over_top: Any) -> Any:
    """Distance to a prism from its horizontal distance and the height over its top: the
    larger of the two, and the Euclidean distance to the top's edge when both are positive
    (smoothly: sqrt of the positive parts' squares, plus the max when inside)."""
    h = ca.fmax(horizontal, 0.0)
    v = ca.fmax(height_over_top, 0.0)
    outside = ca.sqrt(h * h + v * v + 1e-12) - 1e-6
    inside = ca.fmin(ca.fmax(horizontal, height_over_top), 0.0)
    return outside + inside


@lru_cache(maxsize=256)
def _prism_function(key: tuple) -> ca.Function:
    triangles_flat, top, k = key
    triangles = [np.array(t).reshape(3, 2) for t in triangles_flat]
    e, n, u = ca.SX.sym("east"), ca.SX.sym("north"), ca.SX.sym("up")
    distance = over_top(_horizontal(triangles, e, n, k), u - top)
    return ca.Function("prism_clearance", [e, n, u], [distance])


def _segment_distance(a: np.ndarray, b: np.ndarray, p: Any) -> Any:
    ab = b - a
    t = ca.fmin(ca.fmax(ca.dot(p - a, ab) / float(ab @ ab), 0.0), 1.0)
    gap = p - (a + t * ab)
    return ca.sqrt(ca.dot(gap, gap) + WIRE_EPS_M**2) - WIRE_EPS_M


@lru_cache(maxsize=256)
def _wire_function(key: tuple) -> ca.Function:
    points_flat, radius, k = key
    points = np.array(points_flat).reshape(-1, 3)
    e, n, u = ca.SX.sym("east"), ca.SX.sym("north"), ca.SX.sym("up")
    p = ca.vertcat(e, n, u)
    segments = [_segment_distance(a, b, p) for a, b in zip(points[:-1], points[1:], strict=True)]
    return ca.Function("wire_clearance", [e, n, u], [_soft_min(segments, k) - radius])


def clearance_function(obstacle: Obstacle, sharpness_per_m: float = SHARPNESS_PER_M):
    """``d(east, north, up)`` (m), the smooth signed distance to ``obstacle`` as a CasADi
    function (built once per obstacle and sharpness)."""
    if isinstance(obstacle, Wire):
        flat = tuple(np.round(obstacle.points_m, 9).ravel().tolist())
        return _wire_function((flat, obstacle.radius_m, sharpness_per_m))
    triangles = tuple(tuple(np.round(t, 9).ravel().tolist()) for t in _triangles(obstacle.polygon))
    top = obstacle.top_m if isinstance(obstacle, Prism) else NO_TOP_M
    return _prism_function((triangles, top, sharpness_per_m))


def smooth_clearance_m(
    obstacle: Obstacle, east: Any, north: Any, up: Any, sharpness_per_m: float = SHARPNESS_PER_M
) -> Any:
    """The smooth signed distance (m) of a point to ``obstacle``: numbers or CasADi symbols;
    where positive, at most :func:`exact_clearance_m`."""
    value = clearance_function(obstacle, sharpness_per_m)(east, north, up)
    return float(value) if isinstance(value, ca.DM) else value


def exact_clearance_m(obstacle: Obstacle, points_m: np.ndarray) -> np.ndarray:
    """The exact signed distance (m, negative inside) of ENU points (N x 3) to ``obstacle``."""
    import shapely

    points = np.atleast_2d(np.asarray(points_m, dtype=float))
    if isinstance(obstacle, Wire):
        return _wire_exact(obstacle, points)
    shapes = shapely.points(points[:, 0], points[:, 1])
    distance = shapely.distance(obstacle.polygon.boundary, shapes)
    horizontal = np.where(shapely.contains(obstacle.polygon, shapes), -distance, distance)
    top = obstacle.top_m if isinstance(obstacle, Prism) else NO_TOP_M
    over = points[:, 2] - top
    h, v = np.maximum(horizontal, 0.0), np.maximum(over, 0.0)
    return np.hypot(h, v) + np.minimum(np.maximum(horizontal, over), 0.0)


def _wire_exact(wire: Wire, points: np.ndarray) -> np.ndarray:
    best = np.full(len(points), np.inf)
    for a, b in zip(wire.points_m[:-1], wire.points_m[1:], strict=True):
        ab = b - a
        t = np.clip((points - a) @ ab / float(ab @ ab), 0.0, 1.0)
        gap = points - (a + t[:, None] * ab)
        best = np.minimum(best, np.linalg.norm(gap, axis=1))
    return best - wire.radius_m
