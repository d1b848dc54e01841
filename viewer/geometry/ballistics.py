"""Ideal ballistic flight of a released parcel down to the sloped terrain.

The planner assumes the payload falls without drag once released (the paper's
assumption 8): ``p(t) = p0 + v0 t - g t^2 / 2 e_z``. The viewer draws that arc
until it meets the terrain plane ``z = r . (x, y)``.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from viewer.geometry.terrain import FloatArray

GRAVITY_MPS2 = 9.80665
"""g, standard gravity; the same value the planner uses."""


def fall_time(position_m: npt.ArrayLike, velocity_mps: npt.ArrayLike, r: FloatArray) -> float:
    """t_ff: time from release until the parcel meets the terrain, seconds.

    The height above the terrain, ``h(t) = p_z + v_z t - g t^2 / 2 - r . (p_xy + v_xy t)``,
    is a downward parabola; the fall ends at its positive root. A parcel
    released at or below the terrain lands at once (0).
    """
    p = np.asarray(position_m, dtype=np.float64)
    v = np.asarray(velocity_mps, dtype=np.float64)
    r = np.asarray(r, dtype=np.float64)
    h0 = p[2] - float(r @ p[:2])
    climb = v[2] - float(r @ v[:2])
    if h0 <= 0.0:
        return 0.0
    a = 0.5 * GRAVITY_MPS2
    return (climb + math.sqrt(climb * climb + 4.0 * a * h0)) / (2.0 * a)


def position_after(
    position_m: npt.ArrayLike, velocity_mps: npt.ArrayLike, t_s: npt.ArrayLike
) -> FloatArray:
    """Parcel position ``t_s`` seconds after release (no drag): shape (..., 3)."""
    p = np.asarray(position_m, dtype=np.float64)
    v = np.asarray(velocity_mps, dtype=np.float64)
    t = np.asarray(t_s, dtype=np.float64)[..., None]
    drop = np.array([0.0, 0.0, 0.5 * GRAVITY_MPS2])
    return p + v * t - drop * t * t


def arc(
    position_m: npt.ArrayLike, velocity_mps: npt.ArrayLike, r: FloatArray, samples: int = 48
) -> FloatArray:
    """The parcel's path from release to impact on the terrain: (samples, 3).

    The last point is the impact; the first is the release point.
    """
    t_end = fall_time(position_m, velocity_mps, r)
    return position_after(position_m, velocity_mps, np.linspace(0.0, t_end, samples))
