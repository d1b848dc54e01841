"""The payload after release, per sample, down to the terrain plane: ideal or with drag.

The paper's payload is an ideal ballistic point (section III, assumption 8):
released at (p_x, p_y, p_z) with (v_x, v_y, v_z) in the frame of T, it lands
where its height above the terrain plane, ``h + (v_z - r . v) t - g t^2 / 2``,
is zero (the G of eq. 12, with eq. 18's terrain extended across the track).

With a ballistic coefficient beta = m / (C_D A) (kg/m^2) the payload also feels
its drag, ``-(rho / (2 beta)) |v - w| (v - w)``, in the true mean wind w; that
flight is integrated (RK4, :data:`DRAG_STEP_S`) to the terrain and the
crossing interpolated. Gusts are left out of the fall: it lasts about 0.7 s,
against gust time scales of seconds, so the mean-wind error dominates.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from planner.model.constants import GRAVITY_MPS2

DRAG_STEP_S = 0.01
MAX_FALL_S = 30.0


@dataclass(frozen=True)
class Release:
    """Where and how fast the payload leaves, per sample (arrays (n,)), in the frame of T."""

    p_x: np.ndarray
    v_x: np.ndarray
    p_z: np.ndarray
    v_z: np.ndarray
    p_y: np.ndarray
    v_y: np.ndarray


@dataclass(frozen=True)
class Landing:
    """Landing point along x_T and across (y_T) from the target (m), and the fall time (s)."""

    along: np.ndarray
    across: np.ndarray
    fall_time: np.ndarray


def fall_time(height_m, closing_mps):
    """t_ff of the ideal point: the positive root of h + c t - g t^2 / 2 = 0 (G, eq. 12)."""
    disc = closing_mps * closing_mps + 2.0 * GRAVITY_MPS2 * height_m
    return (closing_mps + np.sqrt(np.maximum(disc, 0.0))) / GRAVITY_MPS2


def ideal_landing(release: Release, rise: float, side: float, ground: Any = None) -> Landing:
    """The ideal ballistic landing; ``rise`` = x_T . r, ``side`` = y_T . r (eq. 18); over a
    DEM (``ground``, a ``planner.terrain.site.DemLine``) where the arc in plane T meets the
    raster along the heading (the ground across the track taken as on it)."""
    if ground is not None:
        along = np.asarray(ground.landing_px(release.p_x, release.v_x, release.p_z, release.v_z))
        speed = np.where(np.abs(release.v_x) > 1e-9, release.v_x, 1e-9)
        t = (along - release.p_x) / speed
        return Landing(along, release.p_y + release.v_y * t, t)
    height = release.p_z - rise * release.p_x - side * release.p_y
    closing = release.v_z - rise * release.v_x - side * release.v_y
    t = fall_time(height, closing)
    return Landing(release.p_x + release.v_x * t, release.p_y + release.v_y * t, t)


def drag_landing(
    release: Release,
    wind: np.ndarray | Callable[[np.ndarray], np.ndarray],
    ballistic_coefficient: float,
    air_density: float,
    rise: float,
    side: float,
    ground: Any = None,
) -> Landing:
    """The landing with drag; ``wind`` (3, n) along, across, vertical (m/s), or a function
    of the fall's state (6, n) giving it (a wind that changes with height); over a DEM
    (``ground``) on the raster along the heading."""

    def height(s: np.ndarray) -> np.ndarray:
        if ground is None:
            return s[2] - rise * s[0] - side * s[1]
        return s[2] - ground.height_m(s[0])

    c = air_density / (2.0 * ballistic_coefficient)

    def rhs(s):
        air = s[3:] - (wind(s) if callable(wind) else wind)
        speed = np.sqrt((air * air).sum(axis=0))
        acc = -c * speed * air
        acc[2] -= GRAVITY_MPS2
        return np.concatenate([s[3:], acc])

    s = np.array([release.p_x, release.p_y, release.p_z, release.v_x, release.v_y, release.v_z])
    landed = np.full(s.shape[1], np.nan)
    out = s[:3].copy()
    t, h = 0.0, DRAG_STEP_S
    above = height(s)
    while np.isnan(landed).any() and t < MAX_FALL_S:
        k1 = rhs(s)
        k2 = rhs(s + 0.5 * h * k1)
        k3 = rhs(s + 0.5 * h * k2)
        k4 = rhs(s + h * k3)
        s_next = s + h / 6.0 * (k1 + 2.0 * (k2 + k3) + k4)
        above_next = height(s_next)
        hit = np.isnan(landed) & (above_next <= 0.0)
        # Linear interpolation of the crossing within the step (a 10 ms step).
        a = above[hit] / (above[hit] - above_next[hit])
        out[:, hit] = s[:3, hit] + a * (s_next[:3, hit] - s[:3, hit])
        landed[hit] = t + a * h
        s, above, t = s_next, above_next, t + h
    return Landing(out[0], out[1], landed)
