"""A sampled trajectory's exposure to the fire zone: the heat the paper's dive avoids.

The paper's argument for the aggressive drop (its introduction) is less time
close to the fire than the conventional drop inside the safe envelope of
eqs. 3-5. The zone is the cylinder of radius R about the target's vertical,
from the terrain up to the plume height H above it. From the samples
(ENU positions and velocities at times t):

- time in zone: the time the path is inside the cylinder. Between two samples
  the margin ``m = min(R - d, H - h)`` (d the horizontal distance to the target,
  h the height above the terrain) is taken as linear, so an interval that
  crosses the wall counts the share on the inside of the crossing;
- lowest height over the zone: the least h of the samples with d <= R;
- peak speed there: the greatest ground speed of the samples inside.

A plan ends at t_f in the terminal box of eq. 18's OCP (past the target,
climbing), often still inside the cylinder. The time in zone then adds the time
the terminal velocity, held, takes to leave it (``time_after_end_s``): else a
plan that ends sooner would look less exposed only because it stops counting.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from planner.model.fire_zone import Zone


@dataclass(frozen=True)
class Exposure:
    """The figures of ``schemas.Exposure``."""

    radius_m: float
    plume_height_m: float
    time_in_zone_s: float
    lowest_height_m: float | None
    peak_speed_mps: float | None
    entered: bool
    time_after_end_s: float

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


GroundOf = Callable[[np.ndarray], np.ndarray]
"""The ground's height under ENU positions (n x 3): a DEM's raster (None: the plane)."""


def zone_margin_m(
    positions: np.ndarray, gradient: tuple[float, float], zone: Zone, ground: GroundOf | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(margin, horizontal distance, height above terrain) of ENU ``positions`` (n x 3);
    the margin ``min(R - d, H - h)`` is positive inside the cylinder. The terrain is the
    plane of gradient r, or ``ground`` (a DEM's raster under each position)."""
    distance = np.hypot(positions[:, 0], positions[:, 1])
    if ground is not None:
        terrain = ground(positions)
    else:
        terrain = positions[:, 0] * gradient[0] + positions[:, 1] * gradient[1]
    height = positions[:, 2] - terrain
    margin = np.minimum(zone.radius_m - distance, zone.plume_height_m - height)
    return margin, distance, height


def time_inside_s(times: np.ndarray, margin: np.ndarray) -> float:
    """Time with ``margin > 0``, the margin linear between samples (module docstring)."""
    total = 0.0
    if len(times) < 2:
        return total
    for t0, t1, m0, m1 in zip(times[:-1], times[1:], margin[:-1], margin[1:], strict=True):
        dt = t1 - t0
        if m0 > 0 and m1 > 0:
            total += dt
        elif m0 > 0 or m1 > 0:  # one end inside: the share before or after the crossing
            inside = max(m0, m1)
            total += dt * inside / (abs(m0) + abs(m1))
    return float(total)


def time_to_leave_s(
    position: np.ndarray,
    velocity: np.ndarray,
    gradient: tuple[float, float],
    zone: Zone,
    ground: GroundOf | None = None,
) -> float:
    """Time the held ``velocity`` takes from ``position`` (inside) to leave the cylinder:
    through its wall (|p_xy + v_xy t| = R) or its top (h + (v_z - r . v_xy) t = H); 0 when
    the velocity leaves it nowhere (hovering: the plan says nothing beyond its end)."""
    exits = []
    a = float(velocity[0] ** 2 + velocity[1] ** 2)
    if a > 0.0:
        b = float(position[0] * velocity[0] + position[1] * velocity[1])
        c = float(position[0] ** 2 + position[1] ** 2) - zone.radius_m**2
        exits.append((-b + np.sqrt(max(b * b - a * c, 0.0))) / a)
    climb = float(velocity[2] - gradient[0] * velocity[0] - gradient[1] * velocity[1])
    if climb > 0.0:
        if ground is not None:  # a DEM's ground under the position (its slope left out)
            height = float(position[2] - ground(np.asarray(position)[None, :])[0])
        else:
            height = float(position[2] - gradient[0] * position[0] - gradient[1] * position[1])
        exits.append((zone.plume_height_m - height) / climb)
    return float(max(min(exits), 0.0)) if exits else 0.0


def exposure(
    samples: Sequence[dict],
    gradient: tuple[float, float],
    zone: Zone,
    ground: GroundOf | None = None,
) -> Exposure:
    """The exposure of a sampled trajectory (``t_s``, ``position_m``, ``velocity_mps`` of
    :func:`planner.report.trajectory.sample`) to ``zone`` over terrain of gradient r, or
    over a DEM's ``ground``."""
    times = np.array([s["t_s"] for s in samples], dtype=float)
    positions = np.array([s["position_m"] for s in samples], dtype=float).reshape(-1, 3)
    velocities = np.array([s["velocity_mps"] for s in samples], dtype=float).reshape(-1, 3)
    margin, distance, height = zone_margin_m(positions, gradient, zone, ground)
    over = distance <= zone.radius_m
    inside = margin > 0
    speeds = np.linalg.norm(velocities, axis=1)
    after = 0.0
    if inside.size and inside[-1]:
        after = time_to_leave_s(positions[-1], velocities[-1], gradient, zone, ground)
    return Exposure(
        radius_m=zone.radius_m,
        plume_height_m=zone.plume_height_m,
        time_in_zone_s=time_inside_s(times, margin) + after,
        lowest_height_m=float(height[over].min()) if over.any() else None,
        peak_speed_mps=float(speeds[inside].max()) if inside.any() else None,
        entered=bool(inside.any()),
        time_after_end_s=after,
    )
