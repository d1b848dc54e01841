"""The rows that keep a plan clear of a request's obstacles by their margin, every interval.

A node-only row lets the path between two nodes cut a corner: two nodes clear of an
obstacle's corner by the margin m, a chord of length L apart, leave the chord's middle
as near as ``sqrt(m^2 - L^2/4)`` to it. So each interval is checked at its two nodes and
seven points between (the chord's eighths), each against ``sqrt(m^2 + (L/8)^2 / 4)``:
a point of the obstacle at least that far from the two ends of a sub-chord of length L/8
is at least m from all of it (the worst point lies on the perpendicular bisector), so the
whole chord keeps the margin. Over a flat top the rows bind within
``sqrt(m^2 + L^2/256) - m`` (9 mm for m = 2 m and L = 4 m), so a binding obstacle is seen
as one. The flown path leaves the chord by what one step bends it and the re-flight
leaves the plan by centimetres (as over a DEM's ridge): the verifier reports it
(:mod:`planner.report.obstacles`).

The clearance of a point (p_x, p_z) of plane T (:class:`~planner.airspace.corridor.
AirspaceParameters`, all in p): for a polygon the spline d(p_x) of its horizontal signed
distance with the height over its top, combined as the distance to a prism
(:func:`~planner.airspace.clearance.over_top`); for a power line's segment the 3D
distance to it, less its radius. This applies eq. 18's idea (a clearance at every node)
to obstacles; the stuck-payload branch's intervals keep the same rows.
"""

from __future__ import annotations

from typing import Any

import casadi as ca

from planner.airspace.clearance import over_top
from planner.airspace.corridor import AirspaceParameters

CHORD_PARTS = 8
"""Each interval's chord is checked at this many equal parts' ends."""
SEGMENT_EPS_M = 1e-3
"""m: a segment's distance as ``sqrt(d^2 + eps^2) - eps`` (smooth on the wire itself, at
most eps below d): the rows need it where d is the radius plus the margin."""


def point_clearances(
    air: AirspaceParameters[Any], heading: tuple[Any, Any], px: Any, pz: Any
) -> list[Any]:
    """The signed clearance (m) of the point (p_x, p_z) of plane T to each obstacle."""
    out = [
        over_top(profile.height_m(px), pz - top)
        for profile, top in zip(air.profiles, air.tops_m, strict=True)
    ]
    point = ca.vertcat(px * heading[0], px * heading[1], pz)
    for a, b, radius in air.segments:
        ab = b - a
        t = ca.fmin(ca.fmax(ca.dot(point - a, ab) / (ca.dot(ab, ab) + 1e-9), 0.0), 1.0)
        gap = point - (a + t * ab)
        out.append(ca.sqrt(ca.dot(gap, gap) + SEGMENT_EPS_M**2) - SEGMENT_EPS_M - radius)
    return out


def obstacle_rows(
    air: AirspaceParameters[Any] | None, heading: tuple[Any, Any], nodes: list[list[Any]]
) -> list[Any]:
    """Rows ``>= 0`` for consecutive ``nodes`` (states, p_x first and p_z third): every
    obstacle clear of each interval's chord by the margin (module docstring)."""
    if air is None or not (air.profiles or air.segments):
        return []
    rows = []
    for a, b in zip(nodes[:-1], nodes[1:], strict=True):
        dx, dz = b[0] - a[0], b[2] - a[2]
        part_squared = (dx * dx + dz * dz) / (CHORD_PARTS * CHORD_PARTS)
        needed = ca.sqrt(air.margin_m**2 + part_squared / 4.0 + 1e-8)
        for j in range(CHORD_PARTS + 1):
            share = j / CHORD_PARTS
            px, pz = a[0] + share * dx, a[2] + share * dz
            rows += [c - needed for c in point_clearances(air, heading, px, pz)]
    return rows
