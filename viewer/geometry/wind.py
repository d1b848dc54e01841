"""The wind arrow: where the wind blows, how hard, drawn upwind of the target.

Wind is given as a speed and the bearing it blows FROM (meteorological); its
horizontal velocity is ``-speed * (sin b, cos b)``. It blows parallel to the
terrain, so its vertical component is ``r . w_xy`` (DESIGN.md, "Model").
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from viewer.geometry.terrain import FloatArray, height, unit_vector

WIND_COLOR = (40, 110, 220)


def wind_velocity(speed_mps: float, from_bearing_deg: float, r: FloatArray) -> FloatArray:
    """The wind's ENU velocity (m/s): horizontal ``-speed (sin b, cos b)``, vertical ``r . w``."""
    horizontal = -speed_mps * unit_vector(from_bearing_deg)
    return np.array([horizontal[0], horizontal[1], float(np.asarray(r) @ horizontal)])


def wind_arrow(
    speed_mps: float,
    from_bearing_deg: float,
    r: FloatArray,
    target_xy: npt.ArrayLike,
    metres_per_mps: float = 2.0,
    altitude_m: float = 12.0,
    standoff_m: float = 6.0,
) -> FloatArray | None:
    """The wind arrow as (2, 3) start and end points, or None in calm air.

    The arrow points along the wind velocity, is ``metres_per_mps`` long per m/s
    and ends ``standoff_m`` upwind of the target, ``altitude_m`` above the
    terrain there, so it reads as "the wind blows towards the fire from here".
    """
    if speed_mps <= 0.0:
        return None
    velocity = wind_velocity(speed_mps, from_bearing_deg, r)
    direction = velocity / np.linalg.norm(velocity)
    target_xy = np.asarray(target_xy, dtype=np.float64)
    target = np.array([target_xy[0], target_xy[1], float(height(r, target_xy))])
    end = target + np.array([0.0, 0.0, altitude_m]) - standoff_m * direction
    start = end - metres_per_mps * velocity
    return np.stack([start, end])
