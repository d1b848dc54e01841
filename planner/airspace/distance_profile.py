"""A polygon's horizontal signed distance along a heading's line as a cubic spline for p.

Along the line of plane T a polygon's distance is a function of p_x alone, d(p_x)
(:mod:`planner.airspace.corridor`). :func:`profile_below` fits it with
:data:`OBSTACLE_SAMPLES` coefficients over the stretch where it is near the margin, and
never above the exact distance there (the rows of :mod:`planner.ocp.obstacle_rows` then
hold wherever they are satisfied).
"""

from __future__ import annotations

import numpy as np

from planner.airspace.clearance import exact_clearance_m
from planner.airspace.obstacles import NoFly, Prism
from planner.terrain.spline import ProfileParameters, fit_coefficients

OBSTACLE_SAMPLES = 32
"""Coefficients of a polygon's distance profile d(p_x), over the stretch where it is near
the margin: a problem shape's size (the rows' cost grows with it, :mod:`planner.airspace.
profile_sx`)."""
FINE_STEP_M = 0.05
"""m: the mesh on which a distance profile is fitted and checked against the exact one."""
FIT_SLACK_M = 0.005
"""m: a profile is lowered by this besides, for what the distance does between the fine
mesh's points (a kink where two edges are equally near: up to a slope change times a
quarter of the step)."""
LOWERING_ROUNDS = 4
PROFILE_CAP_M = 3.0
"""m: a distance profile spans where d(p_x) is within this of the margin, clipped to it."""
PAD_SAMPLES = 8
"""Dense samples (2 m) the profile reaches beyond that stretch."""


def flat(obstacle: Prism | NoFly) -> NoFly:
    """The polygon alone (its horizontal distance: a no-fly zone's is the polygon's)."""
    return NoFly(obstacle.name, obstacle.polygon)


def profile_below(
    obstacle: Prism | NoFly,
    heading_xy: tuple[float, float],
    dense: np.ndarray,
    exact: np.ndarray,
    margin_m: float,
) -> ProfileParameters[float]:
    """The cubic spline of d(p_x) (:data:`OBSTACLE_SAMPLES` samples) never above the exact
    distance where it matters (module docstring of :mod:`planner.ocp.obstacle_rows`).

    Only where d is within :data:`PROFILE_CAP_M` of the margin does its value shape a
    row, so the spline spans that stretch of the line alone (finer samples, the kinks of
    a polygon's inside far from its edge in samples) and the distance is clipped to
    [-cap, margin + cap]: inside, any negative value refuses a node below the top, and
    beyond the stretch the spline holds its edge's value, the cap. It is fitted through
    samples, then lowered where it rises above the clipped distance on a
    :data:`FINE_STEP_M` mesh of the stretch (a few rounds, then all of it; ``dense`` and
    ``exact``, the line's coarse samples, find the stretch)."""
    ceiling = margin_m + PROFILE_CAP_M
    clipped = np.clip(exact, -PROFILE_CAP_M, ceiling)
    near = np.nonzero(exact < ceiling)[0]
    if near.size == 0:  # never near: a constant profile at the cap
        return ProfileParameters(float(dense[0]), 1.0, np.full(OBSTACLE_SAMPLES, ceiling))
    lo = float(dense[max(near[0] - PAD_SAMPLES, 0)])
    hi = float(dense[min(near[-1] + PAD_SAMPLES, len(dense) - 1)])
    dense = np.linspace(lo, hi, int(np.ceil((hi - lo) / FINE_STEP_M)) + 1)
    points = np.column_stack((dense * heading_xy[0], dense * heading_xy[1], 0.0 * dense))
    clipped = np.clip(exact_clearance_m(flat(obstacle), points), -PROFILE_CAP_M, ceiling)
    step = (hi - lo) / (OBSTACLE_SAMPLES - 1)
    nodes = lo + step * np.arange(OBSTACLE_SAMPLES)
    values = np.interp(nodes, dense, clipped)
    nearest = np.clip(np.round((dense - lo) / step).astype(int), 0, OBSTACLE_SAMPLES - 1)
    for _ in range(LOWERING_ROUNDS):
        profile = ProfileParameters(lo, step, fit_coefficients(values))
        above = np.maximum(np.asarray(profile.height_m(dense)) - clipped, 0.0)
        drop = np.zeros(OBSTACLE_SAMPLES)
        np.maximum.at(drop, nearest, above)
        if not drop.any():
            return _lowered(profile, 0.0)
        values = values - np.maximum(drop, np.maximum(np.roll(drop, 1), np.roll(drop, -1)))
    profile = ProfileParameters(lo, step, fit_coefficients(values))
    excess = float(np.max(np.asarray(profile.height_m(dense)) - clipped))
    return _lowered(profile, max(excess, 0.0))


def _lowered(profile: ProfileParameters[float], by_m: float) -> ProfileParameters[float]:
    """The profile lowered by ``by_m`` and :data:`FIT_SLACK_M` (the B-spline's basis sums
    to one: lowering every coefficient lowers it)."""
    return ProfileParameters(
        profile.origin_m, profile.step_m, profile.coefficients - by_m - FIT_SLACK_M
    )
