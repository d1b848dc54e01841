"""A few sampled closed-loop flights of a plan, as paths a viewer can draw (ENU).

The flights are the first ``count`` samples of the Monte Carlo that
:func:`planner.risk.assess.assess` flies with the same ``samples`` and
``seed`` (the same draws; one sample flies alone as it flies among the
others), tracked by the TV-LQR and released on the predicted-impact trigger:
the closed loop of the plan's figures, one flight at a time.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from planner.model.environment import terrain_gradient
from planner.report.manoeuvre import Manoeuvre
from planner.risk.columns import IMPACT
from planner.risk.montecarlo import (
    CLOSED_LOOP_STEPS,
    draw_samples,
    landing_of,
    nominal_tracking,
)
from planner.risk.simulate import Tracking, fly
from planner.risk.uncertainty import Uncertainty
from planner.sim.grid import step_grid
from planner.sim.mass import release_law
from planner.sim.tracker import TrackerWeights

POINTS_PER_FLIGHT = 60
"""At most this many positions per path: enough for a smooth line, small in JSON."""


def sampled_flights(
    plan: Manoeuvre,
    uncertainty: Uncertainty,
    samples: int,
    seed: int,
    count: int,
    weights: TrackerWeights | None = None,
    tracking: Tracking | None = None,
) -> list[dict[str, Any]]:
    """The first ``count`` closed-loop flights of the Monte Carlo (``samples``, ``seed``):
    each ``{"path_m", "release_m", "landing_m", "min_clearance_m"}``, ENU about the target
    (``tracking``: the Monte Carlo's own tracker, when the caller has it)."""
    count = min(count, samples)
    if count <= 0:
        return []
    rng = np.random.default_rng(seed)
    draws = draw_samples(plan, uncertainty, samples, rng).take(slice(0, count))
    tracking = tracking or nominal_tracking(plan, weights or TrackerWeights())
    grid = step_grid(plan, CLOSED_LOOP_STEPS)
    flights = fly(
        grid,
        release_law(plan),
        plan.states[0],
        draws,
        np.arange(count),
        np.full(count, IMPACT),
        tracking,
        record=True,
    )
    assert flights.path is not None
    landed = landing_of(plan, draws, uncertainty).outcomes(
        "predicted_impact", flights, grid, slice(0, count), np.zeros(count, dtype=bool)
    )
    keep = _thinned(len(flights.path))
    release = flights.release
    return [
        {
            "path_m": [_enu(plan, z[0, c], z[5, c], z[2, c]) for z in flights.path[keep]],
            "release_m": _enu(plan, release.p_x[c], release.p_y[c], release.p_z[c]),
            "landing_m": _on_terrain(plan, landed.along[c], landed.across[c]),
            "min_clearance_m": float(flights.min_clearance[c]),
        }
        for c in range(count)
    ]


def _thinned(points: int) -> np.ndarray:
    """Indices of at most :data:`POINTS_PER_FLIGHT` points, the first and the last among them."""
    return np.unique(np.linspace(0, points - 1, min(points, POINTS_PER_FLIGHT)).round().astype(int))


def _enu(plan: Manoeuvre, along: float, across: float, up: float) -> list[float]:
    """ENU of a point ``along`` x_T, ``across`` y_T (to the left) and ``up``."""
    east, north = plan.heading_xy
    return [
        float(along * east - across * north),
        float(along * north + across * east),
        float(up),
    ]


def _on_terrain(plan: Manoeuvre, along: float, across: float) -> list[float]:
    """ENU of the terrain point ``along`` and ``across`` the track from the target."""
    x, y, _ = _enu(plan, along, across, 0.0)
    r_e, r_n = terrain_gradient(plan.scenario.environment.terrain)
    return [x, y, float(r_e * x + r_n * y)]
