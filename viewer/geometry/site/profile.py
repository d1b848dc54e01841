"""A path against the real ground: its clearance band and its terrain profile.

The plan keeps ``h_min`` above the ground (eq. 18's clearance constraint, flown over
the DEM's profile along the heading); the band shows that floor: the path dropped to
``h_min`` above the ground under each of its points, and a curtain between the two, so
where the path comes near its floor reads at a glance. The profile is the same along the
path's horizontal distance: the ground under it, the floor and the path's height, for a
plot.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from viewer.geometry.site.ground import FloatArray, Ground

IntArray = npt.NDArray[np.int64]


@dataclass(frozen=True)
class Profile:
    """Along a path: horizontal distance (from its first point), ground, floor, path."""

    distance_m: FloatArray
    ground_m: FloatArray
    floor_m: FloatArray
    path_m: FloatArray

    @property
    def clearance_m(self) -> FloatArray:
        """The path's height above the ground under it."""
        return self.path_m - self.ground_m

    def least(self) -> tuple[float, float]:
        """(distance, clearance) where the path is lowest over the ground (NaN ignored)."""
        k = int(np.nanargmin(self.clearance_m))
        return float(self.distance_m[k]), float(self.clearance_m[k])


def profile_of(path_m: npt.ArrayLike, ground: Ground, min_clearance_m: float) -> Profile:
    """The path (N, 3) against ``ground``: NaN where it leaves the grid."""
    p = np.asarray(path_m, dtype=np.float64)
    steps = np.linalg.norm(np.diff(p[:, :2], axis=0), axis=1)
    distance = np.concatenate([[0.0], np.cumsum(steps)])
    under = ground.height(p[:, 0], p[:, 1])
    return Profile(distance, under, under + min_clearance_m, p[:, 2])


def clearance_band(
    path_m: npt.ArrayLike, ground: Ground, min_clearance_m: float
) -> tuple[FloatArray, FloatArray, IntArray, np.ndarray]:
    """The floor line (N, 3), the curtain from it up to the path (vertices (2N, 3), faces),
    and per point whether the path is below its floor. Points off the grid keep the
    path's own height as their floor (no curtain there)."""
    p = np.asarray(path_m, dtype=np.float64)
    prof = profile_of(p, ground, min_clearance_m)
    floor_z = np.where(np.isfinite(prof.floor_m), prof.floor_m, p[:, 2])
    floor = np.column_stack([p[:, :2], floor_z])
    vertices = np.concatenate([floor, p])
    n = len(p)
    k = np.arange(n - 1)
    faces = np.concatenate(
        [np.stack([k, k + 1, n + k + 1], -1), np.stack([k, n + k + 1, n + k], -1)]
    )
    below = p[:, 2] < floor_z - 1e-9
    return floor, vertices, faces.astype(np.int64), below
