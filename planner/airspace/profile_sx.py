"""A distance profile's cubic B-spline written out in SX: the obstacle rows' d(p_x).

:func:`~planner.terrain.spline.profile_function` is an MX ``bspline`` called from the
problem's SX graph: a call node, whose Jacobian and Hessian are calls too. At the
hundreds of points the obstacle rows read (every interval's chord, bench/README.md,
"Plans around obstacles") those calls cost 20-30 ms a Hessian on CasADi's VM, against
under 1 ms for the rest of the problem. Here the same spline (its knots, its parametric
coefficients) is its piecewise cubic: the polynomial coefficients of each knot span are
fixed linear combinations of the B-spline's (scipy's ``PPoly.from_spline`` of each basis
spline, once per size), formed once per problem in SX and shared by every point, and a
point's value is the sum over spans of its span's cubic times the span's indicator.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

import casadi as ca
import numpy as np

from planner.terrain.spline import DEGREE, ProfileParameters, knots


@lru_cache(maxsize=8)
def span_matrix(samples: int) -> tuple[np.ndarray, np.ndarray]:
    """(the spans' left ends in u, the map M of shape (4, spans, samples)): span i's cubic
    is ``sum_m (M[m, i] @ c) (u - u_i)^(3 - m)``."""
    from scipy.interpolate import BSpline, PPoly

    t = np.array(knots(samples))
    pieces = []
    for j in range(samples):
        unit = np.zeros(samples)
        unit[j] = 1.0
        pieces.append(PPoly.from_spline(BSpline(t, unit, DEGREE)))
    breaks = pieces[0].x
    keep = np.diff(breaks) > 0.0
    matrix = np.stack([p.c for p in pieces], axis=-1)[:, keep, :]
    return breaks[:-1][keep], matrix


class SxProfile:
    """One profile's spans in SX (built once per problem, read at many points)."""

    def __init__(self, profile: ProfileParameters[Any]) -> None:
        self.samples = int(profile.coefficients.numel())
        self.origin, self.step = profile.origin_m, profile.step_m
        self.starts, matrix = span_matrix(self.samples)
        c = profile.coefficients
        self.spans = [
            [ca.mtimes(ca.DM(matrix[m, i][None, :]), c) for m in range(DEGREE + 1)]
            for i in range(len(self.starts))
        ]

    def heights(self, pxs: list[Any]) -> list[Any]:
        """d(p_x) at each of ``pxs``: the spline, its end values held outside (as the MX
        one); formed as vectors over all the points at once (one Python operation a span,
        not a point: the problem's build)."""
        px = ca.vertcat(*pxs)
        u = ca.fmin(ca.fmax((px - self.origin) / self.step, 0.0), float(self.samples - 1))
        total = ca.SX.zeros(px.numel())
        last = len(self.starts) - 1
        for i, (start, span) in enumerate(zip(self.starts, self.spans, strict=True)):
            s = u - float(start)
            cubic = ((span[0] * s + span[1]) * s + span[2]) * s + span[3]
            weight = 1.0
            if i < last:
                weight = weight * (u <= float(self.starts[i + 1]))
            if i > 0:
                weight = weight * (u > float(start))
            total = total + weight * cubic
        return [total[k] for k in range(px.numel())]
