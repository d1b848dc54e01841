"""The global heading: a coarse sweep, then free-heading refinement in the best basins.

The cost over heading has several local optima (the paper's Fig. 7: downwind
against downhill), so a free-heading NLP started anywhere finds the nearest
one. The search therefore solves a coarse fixed-heading problem around the
allowed circle or sector (each solve warm-started from its neighbour), keeps
the best local minima of that curve, and refines each with the heading free
inside a window around it. The window's two edges are linear constraints on
x_T; together with ||x_T|| = 1 they keep the refinement in its basin.
"""

from __future__ import annotations

import math

from planner.environment import unit_vector

SWEEP_STEP_DEG = 30.0
WINDOW_HALF_WIDTH_DEG = 40.0
MAX_REFINED_BASINS = 2


def sweep_headings(sector: tuple[float, float] | None, step_deg: float = SWEEP_STEP_DEG) -> list[float]:
    """Headings for the coarse sweep: the circle, or the sector with its two edges."""
    if sector is None:
        return [i * step_deg for i in range(int(round(360.0 / step_deg)))]
    lo, hi = sector
    width = (hi - lo) % 360.0
    count = max(int(math.ceil(width / step_deg)), 1)
    return [(lo + width * i / count) % 360.0 for i in range(count + 1)]


def local_minima(headings: list[float], costs: list[float | None], circular: bool) -> list[int]:
    """Indices of the sweep's local minima (solved points only), best first."""
    solved = [i for i, c in enumerate(costs) if c is not None]
    if not solved:
        return []
    minima = []
    for pos, i in enumerate(solved):
        neighbours = []
        if pos > 0 or circular:
            neighbours.append(solved[pos - 1])
        if pos < len(solved) - 1 or circular:
            neighbours.append(solved[(pos + 1) % len(solved)])
        if all(costs[i] <= costs[j] for j in neighbours if j != i):
            minima.append(i)
    return sorted(minima, key=lambda i: costs[i])[:MAX_REFINED_BASINS]


def window(center_deg: float, sector: tuple[float, float] | None,
           half_width_deg: float = WINDOW_HALF_WIDTH_DEG) -> tuple[float, float]:
    """The refinement window [lo, hi] (clockwise) around a sweep minimum, inside the sector."""
    lo, hi = center_deg - half_width_deg, center_deg + half_width_deg
    if sector is not None:
        s_lo, s_hi = sector
        width = (s_hi - s_lo) % 360.0
        offset = (center_deg - s_lo) % 360.0  # where the centre sits in the sector
        lo = center_deg - min(half_width_deg, offset)
        hi = center_deg + min(half_width_deg, width - offset)
    return lo % 360.0, hi % 360.0


def window_parameters(lo_deg: float, hi_deg: float) -> dict[str, float]:
    """Normals n_a, n_b with n . x_T >= 0 for x_T clockwise of lo and anticlockwise of hi."""
    ae, an = unit_vector(lo_deg)
    be, bn = unit_vector(hi_deg)
    # Rotating lo by +90 degrees (clockwise on the compass) and hi by -90 degrees.
    return {"window_a_e": an, "window_a_n": -ae, "window_b_e": -bn, "window_b_n": be}


def in_sector(heading_deg: float, sector: tuple[float, float] | None, slack_deg: float = 1e-6) -> bool:
    if sector is None:
        return True
    lo, hi = sector
    return (heading_deg - lo) % 360.0 <= (hi - lo) % 360.0 + slack_deg
