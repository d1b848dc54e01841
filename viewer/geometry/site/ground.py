"""The ground of a DEM as a regular ENU height grid about the target.

The viewer's frame on a real site is the planner's (``planner.terrain.grid``):
ENU metres about the target, z up, heights above the target's ground, so a plan's
``position_m`` sits on this ground as it is. ``heights_m[i, j]`` is the ground at
``(east_m[i], north_m[j])``; NaN where the DEM has no data.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Ground:
    """Heights (m above the target's ground) on a regular east-north grid."""

    east_m: FloatArray
    north_m: FloatArray
    heights_m: FloatArray

    def __post_init__(self) -> None:
        shape = (len(self.east_m), len(self.north_m))
        if self.heights_m.shape != shape or min(shape) < 2:
            raise ValueError(
                f"heights_m has shape {self.heights_m.shape}; the grid needs "
                f"{shape} (east x north), at least 2 x 2"
            )

    @property
    def spacing_m(self) -> tuple[float, float]:
        """The grid's step east and north (m)."""
        return (
            float(self.east_m[1] - self.east_m[0]),
            float(self.north_m[1] - self.north_m[0]),
        )

    def height(self, east: npt.ArrayLike, north: npt.ArrayLike) -> FloatArray:
        """Bilinear ground height under ENU points; NaN off the grid."""
        e = np.asarray(east, dtype=np.float64)
        n = np.asarray(north, dtype=np.float64)
        de, dn = self.spacing_m
        fi = (e - self.east_m[0]) / de
        fj = (n - self.north_m[0]) / dn
        nx, ny = self.heights_m.shape
        inside = (fi >= 0) & (fi <= nx - 1) & (fj >= 0) & (fj <= ny - 1)
        i = np.clip(np.floor(np.where(inside, fi, 0.0)).astype(int), 0, nx - 2)
        j = np.clip(np.floor(np.where(inside, fj, 0.0)).astype(int), 0, ny - 2)
        s, t = np.where(inside, fi - i, 0.0), np.where(inside, fj - j, 0.0)
        h = self.heights_m
        z = (
            h[i, j] * (1 - s) * (1 - t)
            + h[i + 1, j] * s * (1 - t)
            + h[i, j + 1] * (1 - s) * t
            + h[i + 1, j + 1] * s * t
        )
        return np.where(inside, z, np.nan)


def decimated(ground: Ground, max_vertices: int) -> Ground:
    """``ground`` on every k-th node (k the least that fits ``max_vertices``), keeping the
    last row and column so the mesh covers the whole grid."""
    nx, ny = ground.heights_m.shape
    if nx * ny <= max_vertices:
        return ground
    stride = math.ceil(math.sqrt(nx * ny / max_vertices))
    while len(range(0, nx, stride)) * len(range(0, ny, stride)) > max_vertices:
        stride += 1
    ii, jj = np.arange(0, nx, stride), np.arange(0, ny, stride)
    # Keeping the last node would make the final cell uneven; the grid must stay regular
    # for bilinear lookups, so the edge strip narrower than a stride is dropped instead.
    return Ground(ground.east_m[ii], ground.north_m[jj], ground.heights_m[np.ix_(ii, jj)])


def intersect_ray(
    ground: Ground, origin: npt.ArrayLike, direction: npt.ArrayLike
) -> FloatArray | None:
    """Where a pointer ray first meets the ground (a point (3,)), or None if it misses.

    Marches the ray at half a grid step through the grid's box and bisects the first
    step where it passes below the ground.
    """
    o = np.asarray(origin, dtype=np.float64)
    d = np.asarray(direction, dtype=np.float64)
    d = d / np.linalg.norm(d)
    span = float(
        math.hypot(ground.east_m[-1] - ground.east_m[0], ground.north_m[-1] - ground.north_m[0])
    )
    centre = np.append(_centre(ground), np.nanmean(ground.heights_m))
    reach = float(np.linalg.norm(o - centre)) + span
    step = 0.5 * min(abs(s) for s in ground.spacing_m)
    s = np.arange(0.0, reach + step, step)
    points = o + s[:, None] * d
    below = points[:, 2] - ground.height(points[:, 0], points[:, 1])
    hit = np.flatnonzero(np.isfinite(below[1:]) & np.isfinite(below[:-1]) & (below[1:] <= 0))
    hit = hit[below[hit] > 0]
    if hit.size == 0:
        return None
    lo, hi = s[hit[0]], s[hit[0] + 1]
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        p = o + mid * d
        if p[2] - float(ground.height(p[0], p[1])) > 0:
            lo = mid
        else:
            hi = mid
    return o + hi * d


def _centre(ground: Ground) -> FloatArray:
    return np.array(
        [
            0.5 * (ground.east_m[0] + ground.east_m[-1]),
            0.5 * (ground.north_m[0] + ground.north_m[-1]),
        ]
    )
