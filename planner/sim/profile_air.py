"""The Monte Carlo's wind with height: the plan's profile, perturbed per sampled flight.

With a wind profile (``environment.wind.profile``) a sampled flight's true mean wind is
the planned profile with its speed scaled and its direction turned, at every height
alike: the uniform wind's speed error becomes a scale ``1 + e_speed / u_ref`` (u_ref the
law's reference speed, or the fastest layer's; at least the speed error's sigma, so a
calm profile is not scaled by a near-zero division) and its bearing error a rotation of
the whole profile. The air a flight meets is then that profile at its own height above
the ground (its p_z over the plane or the DEM's raster along the heading, and the
plane's rise across the track), projected on the plane T like the uniform wind
(parallel to the terrain, eq. 2's w); the gusts come on top as before.

:func:`perturbed_profile_air` is the whole rule, one function on numpy columns (the
flights' steps, the pull-out's tail and the payload's fall with drag call it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from planner.airspace.wind_profile import profile_values, profile_wind
from planner.model.environment import in_plane, terrain_gradient, wind_velocity


@dataclass(frozen=True)
class ProfileAir:
    """A plan's wind profile as the Monte Carlo flies it: the model, its numbers, the
    reference wind (east, north), the terrain's gradient, x_T and the ground under the
    track (``Ground``: the plane or the DEM's raster along the heading)."""

    kind: str
    values: tuple[float, ...]
    reference: tuple[float, float]
    gradient: tuple[float, float]
    heading_xy: tuple[float, float]
    ground: Any
    side_slope: float
    reference_speed: float


def profile_air_of(plan: Any, side_slope: float) -> ProfileAir | None:
    """The :class:`ProfileAir` of a ``planner.report.manoeuvre.Manoeuvre`` (None without a
    profile: the uniform wind's path is unchanged)."""
    if not plan.profiled:
        return None
    scenario = plan.scenario
    wind = scenario.environment.wind
    values = profile_values(wind.profile)
    kind = plan.shape.wind_profile
    if kind.startswith("layers"):
        count = len(values) // 3
        speed = max(float(np.hypot(values[count + i], values[2 * count + i])) for i in range(count))
    else:
        speed = wind.speed_mps
    return ProfileAir(
        kind=kind,
        values=values,
        reference=wind_velocity(wind),
        gradient=terrain_gradient(scenario.environment.terrain),
        heading_xy=plan.heading_xy,
        ground=plan.ground,
        side_slope=side_slope,
        reference_speed=speed,
    )


def wind_scale(profile: ProfileAir, speed_error: np.ndarray, sigma: float) -> np.ndarray:
    """(S,) each flight's scale of the profile's speed for its speed error (m/s)."""
    return np.maximum(1.0 + speed_error / max(profile.reference_speed, sigma, 1e-9), 0.0)


def perturbed_profile_air(
    profile: ProfileAir,
    px: np.ndarray,
    py: np.ndarray,
    pz: np.ndarray,
    scale: np.ndarray,
    rotation: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The true mean wind (along, across, vertical; m/s) of each column at its position
    (p_x along, p_y across, p_z up, per column): the profile at its height above the
    ground, turned clockwise by ``rotation`` (rad: a wind from bearing b + rotation) and
    scaled by ``scale``."""
    height = np.asarray(pz) - profile.ground.height_m(px) - profile.side_slope * np.asarray(py)
    east, north = profile_wind(profile.kind, profile.values, profile.reference, height)
    cos, sin = np.cos(rotation), np.sin(rotation)
    turned = (scale * (east * cos + north * sin), scale * (north * cos - east * sin))
    air = in_plane(turned, profile.gradient, profile.heading_xy)
    return air.wind_along, air.wind_across, air.wind_vertical
