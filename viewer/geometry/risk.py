"""A plan's risk as geometry: landing ellipses, the clearance band, sampled flights.

Pure functions of a ``schemas.Plan`` with a ``risk`` (docs/risk.md), in the
plan's frame (ENU, origin at the target), so :mod:`viewer.views.risk` only puts
them on screen.

- **Landing ellipses** (ellipses, not CEP circles): the landings of the
  closed loop (predicted-impact trigger) as a Gaussian with the figures' mean
  and standard deviation along and across the heading; the 50 % and 90 %
  ellipses have semi-axes k sigma with k = sqrt(-2 ln(1 - p)) (1.18 and 2.15),
  centred on the mean landing, on the terrain. The CEP50 and CEP90 radii,
  about the target, are in the summary.
- **Clearance band**: the path, and below it the path lowered by what the
  worst 5 % of closed-loop flights lose of the minimum clearance (the verified
  minimum minus the Monte Carlo's p05): the band's lower edge is where 1 in
  20 flights passes at its closest point.
- **Sampled flights**: the plan's ``risk.sample_flights`` as polylines.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

import schemas
from viewer.geometry import manoeuvre, terrain
from viewer.geometry.terrain import FloatArray

SAMPLE_FLIGHTS = 8
"""Sampled closed-loop flights the viewer asks the service for (risk.sample_flights)."""
LOOP = "closed_loop"
"""The figures the scene draws: the tracker with the predicted-impact trigger."""
LEVELS = (("50 %", 0.5), ("90 %", 0.9))
"""The landing ellipses, by the share of landings each holds."""
ELLIPSE_POINTS = 72
LIFT_M = 0.08
"""Above the terrain, so the terrain does not hide the lines."""


def ellipse_scale(share: float) -> float:
    """k of the ellipse holding ``share`` of a 2-D Gaussian: sqrt(-2 ln(1 - share))."""
    return math.sqrt(-2.0 * math.log(1.0 - share))


def loop_figures(plan: schemas.Plan, loop: str = LOOP) -> schemas.LoopFigures | None:
    """The figures of ``loop`` (``open_loop``, ``closed_loop``, ...), None without risk."""
    return None if plan.risk is None else getattr(plan.risk, loop)


def track_axes(heading_deg: float) -> tuple[FloatArray, FloatArray]:
    """x_T along the heading and y_T across it, to the left (east, north)."""
    psi = math.radians(heading_deg)
    along = np.array([math.sin(psi), math.cos(psi)])
    return along, np.array([-along[1], along[0]])


@dataclass(frozen=True)
class Ellipse:
    label: str
    share: float
    points_m: FloatArray
    """(ELLIPSE_POINTS + 1, 3) closed, on the terrain."""


def landing_ellipses(plan: schemas.Plan, loop: str = LOOP) -> list[Ellipse]:
    """The 50 % and 90 % landing ellipses of ``loop``; none without risk or heading."""
    figures = loop_figures(plan, loop)
    if figures is None or plan.heading_deg is None:
        return []
    along, across = track_axes(plan.heading_deg)
    a, c = figures.landing_along_m, figures.landing_cross_m
    centre = a.mean * along + c.mean * across
    angle = np.linspace(0.0, 2.0 * math.pi, ELLIPSE_POINTS + 1)
    r = manoeuvre.plan_gradient(plan)
    out = []
    for label, share in LEVELS:
        k = ellipse_scale(share)
        xy = (
            centre
            + np.outer(k * a.std * np.cos(angle), along)
            + np.outer(k * c.std * np.sin(angle), across)
        )
        out.append(Ellipse(label, share, terrain.on_terrain(r, xy, LIFT_M)))
    return out


def clearance_drop_m(plan: schemas.Plan, loop: str = LOOP) -> float | None:
    """What the worst 5 % of flights lose of the minimum clearance (m, at least 0)."""
    figures = loop_figures(plan, loop)
    if figures is None or plan.verification is None:
        return None
    return max(plan.verification.min_clearance_m - figures.min_clearance_m.p05, 0.0)


def clearance_band(plan: schemas.Plan, loop: str = LOOP) -> tuple[FloatArray, FloatArray] | None:
    """(vertices (2N, 3), faces (2N - 2, 3)) of the band hanging under the path by
    :func:`clearance_drop_m`; None without risk or trajectory."""
    drop = clearance_drop_m(plan, loop)
    if drop is None or len(plan.trajectory) < 2:
        return None
    top = np.array([s.position_m for s in plan.trajectory], dtype=np.float64)
    bottom = top - [0.0, 0.0, max(drop, 0.05)]
    vertices = np.concatenate([top, bottom])
    n = len(top)
    i = np.arange(n - 1)
    faces = np.concatenate(
        [np.stack([i, i + 1, n + i], axis=1), np.stack([i + 1, n + i + 1, n + i], axis=1)]
    )
    return vertices, faces.astype(np.uint32)


def band_reaches_terrain(plan: schemas.Plan, loop: str = LOOP) -> bool:
    """Whether 1 flight in 20 comes closer to the terrain than nothing (p05 below 0)."""
    figures = loop_figures(plan, loop)
    return figures is not None and figures.min_clearance_m.p05 < 0.0


def sample_flight_paths(plan: schemas.Plan) -> list[FloatArray]:
    """The sampled closed-loop flights' paths (each (n, 3)), if the plan has them."""
    if plan.risk is None or not plan.risk.sample_flights:
        return []
    return [np.array(f.path_m, dtype=np.float64) for f in plan.risk.sample_flights]


def sample_landings(plan: schemas.Plan) -> FloatArray:
    """(n, 3) where the sampled flights' payloads landed."""
    if plan.risk is None or not plan.risk.sample_flights:
        return np.zeros((0, 3))
    return np.array([f.landing_m for f in plan.risk.sample_flights], dtype=np.float64)
