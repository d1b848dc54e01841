"""The predicted-impact release trigger, as release systems compute it.

From the current (measured) state the trigger predicts where a payload let
go now would land, with the planner's own ideal ballistics (the G of eq. 12
on eq. 18's terrain), and fires when that point reaches the aim: the
landing of the plan's first parcel (the target itself when the plan aims its
first parcel). The crossing time is interpolated between two estimates; the
payload leaves a latency plus jitter later. If the prediction never reaches
the aim, the trigger fires at the planned release plus :data:`WINDOW_S`. It
is armed from :data:`ARM_S` before the planned release, as release systems
arm a window around the planned point: a noisy estimate far from it cannot
fire.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from planner.sim.payload_flight import Release, ideal_landing

ARM_S = 0.5
"""The trigger is armed from this long before the planned release."""
WINDOW_S = 0.5
"""The latest the trigger fires after the planned release: a guard, not a tuning."""


def predicted_impact(
    measured: np.ndarray, rise: float, side: float, ground: Any = None
) -> np.ndarray:
    """Landing along x_T of a payload released now; ``measured`` rows p_x, v_x, p_z,
    v_z, p_y, v_y (6, n); over a DEM (``ground``) on its raster."""
    release = Release(*measured)
    return ideal_landing(release, rise, side, ground).along


def crossing_time(
    t0: float, before: np.ndarray, t1: float, after: np.ndarray, aim: float
) -> np.ndarray:
    """When the prediction crossed ``aim`` between two estimates, or nan where it did not."""
    # An estimate not yet armed (-inf) has no crossing: the caller fires on ``after >= aim``.
    crossed = np.isfinite(before) & (before < aim) & (after >= aim)
    share = np.divide(aim - before, after - before, out=np.zeros_like(before), where=crossed)
    return np.where(crossed, t0 + share * (t1 - t0), np.nan)
