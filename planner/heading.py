"""The global heading: a sweep of fixed headings, then free-heading refinement.

The cost over heading has several local optima (the paper's Fig. 7: downwind
against downhill), so a free-heading NLP started anywhere finds the nearest
one. The search therefore solves the fixed-heading problem around the allowed
circle or sector, keeps the best local minima of that curve, and refines each
with the heading free inside a window around it. The window's two edges are
linear constraints on x_T; with ||x_T|| = 1 they keep the refinement in its
basin. Where the start point is under the slope (or the crosswind too strong)
for some headings, the edges of the flyable range join the sweep: the best run
often lies right at such an edge.
"""

from __future__ import annotations

import math

from planner.environment import unit_vector

SWEEP_STEP_DEG = 45.0
WINDOW_HALF_WIDTH_DEG = 50.0
MAX_REFINED_BASINS = 2


def sweep_headings(
    sector: tuple[float, float] | None, step_deg: float = SWEEP_STEP_DEG
) -> list[float]:
    """Headings for the coarse sweep: the circle, or the sector with its two edges."""
    if sector is None:
        return [i * step_deg for i in range(int(round(360.0 / step_deg)))]
    lo, hi = sector
    width = (hi - lo) % 360.0
    count = max(int(math.ceil(width / step_deg)), 1)
    return [(lo + width * i / count) % 360.0 for i in range(count + 1)]


def sweep_candidates(scenario, sector: tuple[float, float] | None) -> list[float]:
    """Flyable sweep headings in order around the circle or across the sector, with the
    edges of the flyable range (to 0.5 degrees) where it is cut."""
    from planner.feasibility import heading_problem

    grid = sweep_headings(sector)
    flyable = [heading_problem(scenario, h) is None for h in grid]
    out = []
    count = len(grid)
    for i, h in enumerate(grid):
        if flyable[i]:
            out.append(h)
        if sector is not None and i == count - 1:
            break
        j = (i + 1) % count
        if flyable[i] != flyable[j]:
            inside = h if flyable[i] else grid[j]
            span = (grid[j] - h) % 360.0
            a, b = (0.0, span) if flyable[i] else (span, 0.0)  # offsets from h: in, out
            for _ in range(8):
                mid = 0.5 * (a + b)
                if heading_problem(scenario, (h + mid) % 360.0) is None:
                    a = mid
                else:
                    b = mid
            edge = (h + a) % 360.0
            if min(abs(edge - inside) % 360.0, 360.0 - abs(edge - inside) % 360.0) > 1.0:
                out.append(edge)
    return out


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


def window(
    center_deg: float,
    sector: tuple[float, float] | None,
    half_width_deg: float = WINDOW_HALF_WIDTH_DEG,
) -> tuple[float, float]:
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


def in_sector(
    heading_deg: float, sector: tuple[float, float] | None, slack_deg: float = 1e-6
) -> bool:
    if sector is None:
        return True
    lo, hi = sector
    return (heading_deg - lo) % 360.0 <= (hi - lo) % 360.0 + slack_deg
