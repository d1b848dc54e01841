"""The rows that keep a plan clear of a request's obstacles by their margin, every interval.

A node-only row lets the path between two nodes cut a corner: two nodes clear of an
obstacle's corner by the margin m, a chord of length L apart, leave the chord's middle
as near as ``sqrt(m^2 - L^2/4)`` to it. So each interval is checked at its two nodes and
three points between (the chord's quarters), each against ``sqrt(m^2 + (L/4)^2 / 4)``:
a point of the obstacle at least that far from the two ends of a sub-chord of length L/4
is at least m from all of it (the worst point lies on the perpendicular bisector), so the
whole chord keeps the margin. Over a flat top the rows bind within
``sqrt(m^2 + L^2/64) - m`` (3 cm for m = 2 m and L = 4 m; 1 cm for L = 2.3 m), so a
binding obstacle is seen as one (within 0.05 m of its margin). The flown path leaves the
chord by what one step bends it and the re-flight leaves the plan by centimetres (as over
a DEM's ridge): the verifier reports it (:mod:`planner.report.obstacles`).

The clearance of a point (p_x, p_z) of plane T (:class:`~planner.airspace.corridor.
AirspaceParameters`, all in p): for a polygon the spline d(p_x) of its horizontal signed
distance (written out in SX, :mod:`planner.airspace.profile_sx`) with the height over its
top, combined as the distance to a prism
(:func:`~planner.airspace.clearance.over_top`); for a power line's segment the 3D
distance to it, less its radius. This applies eq. 18's idea (a clearance at every node)
to obstacles; the stuck-payload branch's intervals keep the same rows.
"""

from __future__ import annotations

from typing import Any

import casadi as ca

from planner.airspace.clearance import over_top
from planner.airspace.corridor import AirspaceParameters
from planner.airspace.profile_sx import SxProfile

CHORD_PARTS = 4
"""Each interval's chord is checked at this many equal parts' ends."""
SEGMENT_EPS_M = 1e-3
"""m: a segment's distance as ``sqrt(d^2 + eps^2) - eps`` (smooth on the wire itself, at
most eps below d): the rows need it where d is the radius plus the margin."""


def _segment_clearance(a: Any, b: Any, radius: Any, point: Any) -> Any:
    ab = b - a
    t = ca.fmin(ca.fmax(ca.dot(point - a, ab) / (ca.dot(ab, ab) + 1e-9), 0.0), 1.0)
    gap = point - (a + t * ab)
    return ca.sqrt(ca.dot(gap, gap) + SEGMENT_EPS_M**2) - SEGMENT_EPS_M - radius


def obstacle_rows(
    air: AirspaceParameters[Any] | None, heading: tuple[Any, Any], nodes: list[list[Any]]
) -> list[Any]:
    """Rows ``>= 0`` for consecutive ``nodes`` (states, p_x first and p_z third): every
    obstacle clear of each interval's chord by the margin (module docstring)."""
    if air is None or not (air.profiles or air.segments) or len(nodes) < 2:
        return []
    points, needs = [], []
    for a, b in zip(nodes[:-1], nodes[1:], strict=True):
        dx, dz = b[0] - a[0], b[2] - a[2]
        part_squared = (dx * dx + dz * dz) / (CHORD_PARTS * CHORD_PARTS)
        needed = ca.sqrt(air.margin_m**2 + part_squared / 4.0 + 1e-8)
        for j in range(CHORD_PARTS + 1):
            share = j / CHORD_PARTS
            points.append((a[0] + share * dx, a[2] + share * dz))
            needs.append(needed)
    pxs = [px for px, _ in points]
    rows = []
    for profile, top in zip(air.profiles, air.tops_m, strict=True):
        values = SxProfile(profile).heights(pxs)
        rows += [
            over_top(d, pz - top) - needed
            for d, (_, pz), needed in zip(values, points, needs, strict=True)
        ]
    for a, b, radius in air.segments:
        for (px, pz), needed in zip(points, needs, strict=True):
            point = ca.vertcat(px * heading[0], px * heading[1], pz)
            rows.append(_segment_clearance(a, b, radius, point) - needed)
    return rows
