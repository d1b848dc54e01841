"""The planner's terrain plane against a DEM: where a plan that keeps h_min above the plane
would meet the real ground.

Today every plan keeps the clearance H of eq. 18 above the plane
``z = r . (x, y)``. Along a heading's vertical plane T the vehicle is at
``p_x x_T``; at clearance exactly h_min it flies at ``p_x (x_T . r) + h_min``
and hits the ground wherever the DEM rises at least h_min above the plane.
:func:`plane_against_dem` samples that along the heading (the raw raster, or
any surface with ``height_m(east, north)``) and reports each stretch where it
happens, its worst point and depth; :func:`fitted_plane` gives the plane
through the target that fits a grid best (least squares), as grade and
uphill bearing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from planner.model.environment import bearing_deg, terrain_gradient, unit_vector
from planner.model.scenario import Terrain
from planner.terrain.grid import LocalGrid


class Ground(Protocol):
    def height_m(self, east, north) -> np.ndarray: ...


@dataclass(frozen=True)
class Strike:
    """A stretch of p_x along the heading where the plane's clearance band is in the ground."""

    px_from_m: float
    px_to_m: float
    worst_px_m: float
    depth_m: float
    """How far the ground rises above the plane + h_min at the worst point."""


@dataclass(frozen=True)
class PlaneCheck:
    """The DEM against the plane along one heading, sampled every ``step_m``."""

    heading_deg: float
    clearance_m: float
    px_m: np.ndarray
    plane_m: np.ndarray
    ground_m: np.ndarray
    strikes: tuple[Strike, ...]

    @property
    def clear(self) -> bool:
        return not self.strikes

    def describe(self) -> str:
        """The check in an operator's words."""
        if self.clear:
            lowest = float(np.min(self.plane_m + self.clearance_m - self.ground_m))
            return (
                f"along {self.heading_deg:.1f} deg a plan {self.clearance_m:g} m above the "
                f"terrain plane keeps at least {lowest:.1f} m above the DEM"
            )
        parts = [
            f"{-s.px_to_m:.0f} to {-s.px_from_m:.0f} m before the target, up to "
            f"{s.depth_m:.1f} m into the ground"
            if s.px_to_m <= 0
            else f"from {s.px_from_m:.0f} to {s.px_to_m:.0f} m along the heading (target at 0), "
            f"up to {s.depth_m:.1f} m into the ground"
            for s in self.strikes
        ]
        return (
            f"along {self.heading_deg:.1f} deg a plan {self.clearance_m:g} m above the terrain "
            "plane would hit the DEM: " + "; ".join(parts)
        )


def plane_against_dem(
    ground: Ground,
    terrain: Terrain,
    heading_deg: float,
    clearance_m: float,
    px_from_m: float,
    px_to_m: float,
    step_m: float = 0.5,
) -> PlaneCheck:
    """Where along ``heading_deg`` the DEM rises at least ``clearance_m`` above ``terrain``'s
    plane, for p_x from ``px_from_m`` to ``px_to_m``."""
    sx, sy = unit_vector(heading_deg)
    re, rn = terrain_gradient(terrain)
    px = np.arange(px_from_m, px_to_m + step_m / 2, step_m)
    plane = px * (sx * re + sy * rn)
    heights = np.asarray(ground.height_m(px * sx, px * sy), dtype=float)
    if not np.isfinite(heights).all():
        raise ValueError("the ground has no height somewhere along the heading")
    excess = heights - (plane + clearance_m)
    return PlaneCheck(heading_deg, clearance_m, px, plane, heights, _strikes(px, excess))


def _strikes(px: np.ndarray, excess: np.ndarray) -> tuple[Strike, ...]:
    inside = excess >= 0.0
    edges = np.flatnonzero(np.diff(np.concatenate(([0], inside.astype(int), [0]))))
    strikes = []
    for start, stop in zip(edges[::2], edges[1::2], strict=True):
        worst = start + int(np.argmax(excess[start:stop]))
        strikes.append(
            Strike(float(px[start]), float(px[stop - 1]), float(px[worst]), float(excess[worst]))
        )
    return tuple(strikes)


def fitted_plane(grid: LocalGrid, radius_m: float) -> Terrain:
    """The plane through the target that fits the grid within ``radius_m`` best (least
    squares), as the request's grade (percent) and uphill bearing."""
    east, north = np.meshgrid(grid.east_m, grid.north_m, indexing="ij")
    near = np.hypot(east, north) <= radius_m
    a = np.column_stack((east[near], north[near]))
    (re, rn), *_ = np.linalg.lstsq(a, grid.heights_m[near], rcond=None)
    grade = 100.0 * math.hypot(re, rn)
    return Terrain(grade, bearing_deg(re, rn) if grade > 0 else 0.0)
