"""Contour lines of the ground by marching squares.

Each grid cell's four corners are classed above or below the level; an edge whose ends
differ is crossed where the bilinear surface's edge meets the level (linear between the
corners). A cell crossed twice holds one segment; a saddle (crossed four times) holds two,
joined as its centre (the corners' mean) says: the corners on the centre's side connect.
"""

from __future__ import annotations

import math

import numpy as np

from viewer.geometry.site.ground import FloatArray, Ground

ROUND_STEPS_M = (1.0, 2.0, 5.0, 10.0, 20.0, 25.0, 50.0, 100.0, 200.0, 250.0, 500.0)


def contour_interval(relief_m: float, lines: int = 12) -> float:
    """The smallest round step that gives at most ``lines`` contours over ``relief_m``."""
    for step in ROUND_STEPS_M:
        if relief_m / step <= lines:
            return step
    return ROUND_STEPS_M[-1]


def contour_levels(ground: Ground, interval_m: float) -> FloatArray:
    """Every multiple of ``interval_m`` between the ground's lowest and highest point."""
    low, high = np.nanmin(ground.heights_m), np.nanmax(ground.heights_m)
    k = np.arange(math.ceil(low / interval_m), math.floor(high / interval_m) + 1)
    return np.asarray(k * interval_m, dtype=np.float64)


def contour_segments(ground: Ground, level_m: float, lift_m: float = 0.0) -> FloatArray:
    """The contour at ``level_m`` as (N, 2, 3) segments, ``lift_m`` above the level."""
    h = ground.heights_m - level_m
    corners = (h[:-1, :-1], h[1:, :-1], h[1:, 1:], h[:-1, 1:])  # SW, SE, NE, NW
    e0, n0 = np.meshgrid(ground.east_m[:-1], ground.north_m[:-1], indexing="ij")
    de, dn = ground.spacing_m
    corner_xy = ((0, 0), (1, 0), (1, 1), (0, 1))
    points, crossed = [], []
    for k in range(4):  # edge k runs from corner k to corner k + 1
        a, b = corners[k], corners[(k + 1) % 4]
        with np.errstate(invalid="ignore", divide="ignore"):
            t = np.where(a != b, a / (a - b), 0.5)
        (xa, ya), (xb, yb) = corner_xy[k], corner_xy[(k + 1) % 4]
        points.append(
            np.stack([e0 + de * (xa + t * (xb - xa)), n0 + dn * (ya + t * (yb - ya))], -1)
        )
        crossed.append((a >= 0) != (b >= 0))
    valid = np.all([np.isfinite(c) for c in corners], axis=0)
    flags = np.stack(crossed, -1) & valid[..., None]
    count = flags.sum(-1)
    segments = [_pairs_of_two(points, flags, count == 2)]
    segments.extend(_saddle_pairs(points, corners, count == 4))
    xy = np.concatenate(segments) if segments else np.zeros((0, 2, 2))
    z = np.full(xy.shape[:2] + (1,), level_m + lift_m)
    return np.concatenate([xy, z], axis=-1)


def _pairs_of_two(points: list[FloatArray], flags: np.ndarray, cells: np.ndarray) -> FloatArray:
    """One segment per cell crossed on exactly two edges: between those crossings."""
    stacked = np.stack(points, axis=-2)[cells]  # (C, 4, 2)
    which = flags[cells]
    order = np.argsort(~which, axis=-1, kind="stable")[:, :2]
    return np.take_along_axis(stacked, order[..., None], axis=1)


def _saddle_pairs(
    points: list[FloatArray], corners: tuple[FloatArray, ...], cells: np.ndarray
) -> list[FloatArray]:
    """A saddle's two segments. Edges 0..3 are S, E, N, W. When the centre is on the SW
    corner's side, SW and NE connect and the lines cut off SE (S-E) and NW (N-W);
    otherwise they cut off SW (W-S) and NE (E-N)."""
    if not cells.any():
        return []
    p = [q[cells] for q in points]
    centre = sum(c[cells] for c in corners) / 4.0
    same = (centre >= 0) == (corners[0][cells] >= 0)
    first = np.where(same[:, None, None], np.stack([p[0], p[1]], 1), np.stack([p[3], p[0]], 1))
    second = np.where(same[:, None, None], np.stack([p[2], p[3]], 1), np.stack([p[1], p[2]], 1))
    return [first, second]
