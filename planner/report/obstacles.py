"""Each of a request's obstacles against the re-flown path: ``plan.obstacles``.

The verifier's 1 ms re-flight (:func:`planner.report.verify.fly`), up to where the vehicle
is safe after the plan (:func:`planner.report.verify.safe_from`), is checked against
every obstacle with the exact distance (:func:`planner.airspace.clearance.exact_clearance_m`,
shapely and numpy: not the solver's splines): its least clearance, when and where, and
whether it binds (within :data:`BINDS_WITHIN_M` of the margin). The payload's arc is not
checked: it is released, and falls on the target. A plan that comes nearer to one than
its margin less :data:`VIOLATION_TOLERANCE_M` says so in its reason.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from planner.airspace.clearance import exact_clearance_m
from planner.airspace.corridor import KIND_OF

BINDS_WITHIN_M = 0.05
"""An obstacle binds when the path's least clearance is within this of the margin."""
VIOLATION_TOLERANCE_M = 0.05
"""The re-flight may come this much inside the margin (the truth model against the plan's
RK4 steps) before the plan says it breaks it."""


def obstacle_clearances(
    airspace: Any, heading_xy: tuple[float, float], times: np.ndarray, states: np.ndarray
) -> list[dict[str, Any]]:
    """``schemas.ObstacleClearance`` dicts of the flight (``times``, ``states`` in plane T
    along ``heading_xy``), one per obstacle in the request's order."""
    e, n = heading_xy
    points = np.column_stack((states[:, 0] * e, states[:, 0] * n, states[:, 2]))
    out = []
    for obstacle in airspace.order:
        clearance = exact_clearance_m(obstacle, points)
        i = int(np.argmin(clearance))
        least = float(clearance[i])
        out.append(
            {
                "name": obstacle.name,
                "kind": KIND_OF[type(obstacle)],
                "least_clearance_m": least,
                "margin_m": airspace.margin_m,
                "binds": bool(least - airspace.margin_m <= BINDS_WITHIN_M),
                "at_time_s": float(times[i]),
                "at_m": [float(v) for v in points[i]],
            }
        )
    return out


def violation(clearances: list[dict[str, Any]]) -> str | None:
    """Words for the obstacles the re-flight comes nearer to than their margin, or None."""
    broken = [
        c for c in clearances if c["least_clearance_m"] < c["margin_m"] - VIOLATION_TOLERANCE_M
    ]
    if not broken:
        return None
    return "the re-flight breaks an obstacle's margin: " + "; ".join(
        f"{c['name']} at {c['least_clearance_m']:.2f} m (margin {c['margin_m']:g} m, "
        f"t = {c['at_time_s']:.2f} s)"
        for c in broken
    )
