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

from planner.model.environment import terrain_gradient, unit_vector, wind_velocity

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


SCAN_STEP_DEG = 5.0
"""Resolution of the (analytic, cheap) scan for the flyable range of headings."""


def sweep_candidates(scenario, sector: tuple[float, float] | None) -> list[float]:
    """Flyable sweep headings in order around the circle or across the sector.

    The flyable range (start above the terrain, crosswind and start hold within the
    thrust) is scanned every 5 degrees; each flyable run contributes the sweep-grid
    headings inside it, its edges (refined to 0.1 degree) and, if it holds no grid
    heading, its middle.
    """
    from planner.model.feasibility import heading_problem

    def flyable(h: float) -> bool:
        return heading_problem(scenario, h % 360.0) is None

    scan = sweep_headings(sector, SCAN_STEP_DEG)
    ok = [flyable(h) for h in scan]
    circular = sector is None
    n = len(scan)
    if all(ok):
        return sweep_headings(sector)
    if circular and ok[0]:
        # Start the scan at an unflyable heading so that no run wraps around.
        first = ok.index(False)
        scan, ok = scan[first:] + scan[:first], ok[first:] + ok[:first]
    grid = sweep_headings(sector)
    out: list[float] = []
    i = 0
    while i < n:
        if not ok[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and ok[j + 1]:
            j += 1
        lo, hi = scan[i], scan[j]
        if i > 0:
            lo = _edge(flyable, lo, scan[i - 1])
        if j < n - 1 or circular:
            hi = _edge(flyable, hi, scan[(j + 1) % n])
        width = (hi - lo) % 360.0
        inside = [g for g in grid if (g - lo) % 360.0 <= width]
        members = sorted(inside, key=lambda g: (g - lo) % 360.0)
        if not members:
            members = [(lo + 0.5 * width) % 360.0]
        for h in [lo, *members, hi % 360.0]:
            if all(min(abs(h - o) % 360.0, 360.0 - abs(h - o) % 360.0) > 1.0 for o in out):
                out.append(h % 360.0)
        i = j + 1
    return out


Walk = list[tuple[int, int | None]]
"""Sweep headings in the order solved: (index, index of the neighbour it continues from;
None: the envelope guess, as for the start)."""


def sweep_walk(scenario, headings: list[float], circular: bool) -> tuple[int, Walk, Walk]:
    """Where the sweep starts, and its two walks away from there: (start, ahead, back).

    It starts where the envelope guess converges most often: a light tailwind over
    level ground (bench/HISTORY.md).
    From there one walk goes each way: half round the circle each, or to the two
    ends of the sector. The walks are independent, so two processes can take one each.
    """
    we, wn = wind_velocity(scenario.environment.wind)
    ge, gn = terrain_gradient(scenario.environment.terrain)

    def difficulty(h: float) -> float:
        e, n = unit_vector(h)
        return abs(we * e + wn * n - 0.75) + 5.0 * abs(ge * e + gn * n)

    count = len(headings)
    start = min(range(count), key=lambda i: difficulty(headings[i]))
    ahead: Walk
    back: Walk
    if circular:
        half = count // 2
        ahead = [((start + k) % count, (start + k - 1) % count) for k in range(1, half + 1)]
        back = [((start - k) % count, (start - k + 1) % count) for k in range(1, count - half)]
    else:
        ahead = [(i, i - 1) for i in range(start + 1, count)]
        back = [(i, i + 1) for i in range(start - 1, -1, -1)]
    return start, ahead, back


def _edge(flyable, inside: float, outside: float) -> float:
    """The flyable heading nearest to ``outside``, by bisection (0.1 degree)."""
    span = (outside - inside + 180.0) % 360.0 - 180.0  # signed, shortest way
    a, b = 0.0, span
    while abs(b - a) > 0.1:
        mid = 0.5 * (a + b)
        if flyable(inside + mid):
            a = mid
        else:
            b = mid
    return (inside + a) % 360.0


def local_minima(headings: list[float], costs: list[float | None], circular: bool) -> list[int]:
    """Indices of the sweep's local minima (solved points only), best first."""
    solved_costs = {i: c for i, c in enumerate(costs) if c is not None}
    solved = list(solved_costs)
    if not solved:
        return []
    minima = []
    for pos, i in enumerate(solved):
        neighbours = []
        if pos > 0 or circular:
            neighbours.append(solved[pos - 1])
        if pos < len(solved) - 1 or circular:
            neighbours.append(solved[(pos + 1) % len(solved)])
        if all(solved_costs[i] <= solved_costs[j] for j in neighbours if j != i):
            minima.append(i)
    return sorted(minima, key=lambda i: solved_costs[i])[:MAX_REFINED_BASINS]


VERTEX_MIN_OFFSET_DEG = 5.0
"""A vertex closer than this to the sweep's minimum is not worth a further start."""


def sweep_vertex(
    headings: list[float], costs: list[float | None], i: int, circular: bool
) -> float | None:
    """The heading where a parabola through sweep point ``i`` and its two neighbours
    bottoms out, or None (a neighbour unsolved, no minimum between them, or the
    vertex within 5 degrees of heading ``i``).

    A basin's best heading can lie a third of a sweep step from the grid point,
    past a small bump the free-heading refinement from the grid point does not cross.
    """
    count = len(headings)
    lo, hi = ((i - 1) % count, (i + 1) % count) if circular else (i - 1, i + 1)
    if lo < 0 or hi >= count or lo == hi:
        return None
    y0, y1, y2 = costs[lo], costs[i], costs[hi]
    if y0 is None or y1 is None or y2 is None:
        return None
    x0 = -((headings[i] - headings[lo]) % 360.0)
    x2 = (headings[hi] - headings[i]) % 360.0
    curvature = x0 * (y1 - y2) + x2 * (y0 - y1)  # > 0: opens upwards through the three
    if curvature <= 0.0:
        return None
    offset = 0.5 * (x0 * x0 * (y1 - y2) + x2 * x2 * (y0 - y1)) / curvature
    if abs(offset) < VERTEX_MIN_OFFSET_DEG or not x0 < offset < x2:
        return None
    return (headings[i] + offset) % 360.0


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


def in_sector(
    heading_deg: float, sector: tuple[float, float] | None, slack_deg: float = 1e-6
) -> bool:
    if sector is None:
        return True
    lo, hi = sector
    return (heading_deg - lo) % 360.0 <= (hi - lo) % 360.0 + slack_deg
