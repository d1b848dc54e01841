"""The estimators of the risk figures: moments, circular error, quantiles, probabilities.

- mean and standard deviation (``ddof = 1``, the sample standard deviation);
- CEP50 / CEP90: the 50 % and 90 % quantiles of the radial miss
  sqrt(along^2 + across^2) about the target (not about the mean: a bias counts);
- quantiles by numpy's default (linear interpolation between order statistics);
- probabilities as the fraction of samples with a 95 % Wilson score interval,
  which keeps its coverage near 95 % even at zero events, where the normal
  approximation collapses to [0, 0]: with no event in n samples it is
  [0, z^2 / (n + z^2)], about 3.7 / n.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

Z95 = 1.959963984540054
"""The standard normal's 97.5 % quantile."""


def wilson_interval(events: int, trials: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion (95 % by default)."""
    if trials <= 0:
        return (0.0, 1.0)
    p = events / trials
    z2n = z * z / trials
    centre = (p + 0.5 * z2n) / (1.0 + z2n)
    half = z * math.sqrt(p * (1.0 - p) / trials + z * z / (4.0 * trials * trials)) / (1.0 + z2n)
    # At no event (or all) the bound is 0 (1) exactly; rounding would leave 1e-19.
    lo = 0.0 if events == 0 else max(0.0, centre - half)
    hi = 1.0 if events == trials else min(1.0, centre + half)
    return (lo, hi)


def probability(flags: np.ndarray) -> dict[str, Any]:
    """{"estimate", "ci95": [lo, hi]} of the share of True ``flags``."""
    flags = np.asarray(flags, dtype=bool)
    events, trials = int(flags.sum()), int(flags.size)
    lo, hi = wilson_interval(events, trials)
    return {"estimate": events / trials if trials else 0.0, "ci95": [lo, hi]}


def moments(values: np.ndarray) -> dict[str, float]:
    """{"mean", "std"} with the sample standard deviation."""
    values = np.asarray(values, dtype=float)
    std = float(values.std(ddof=1)) if values.size > 1 else 0.0
    return {"mean": float(values.mean()), "std": std}


def circular_errors(along: np.ndarray, across: np.ndarray) -> dict[str, float]:
    """{"cep50_m", "cep90_m"}: quantiles of the radial miss about the target."""
    miss = np.hypot(along, across)
    cep50, cep90 = np.quantile(miss, [0.5, 0.9])
    return {"cep50_m": float(cep50), "cep90_m": float(cep90)}


def clearance_quantiles(min_clearance: np.ndarray) -> dict[str, float]:
    """{"p01", "p05", "p50"} of the minimum clearance (m)."""
    p01, p05, p50 = np.quantile(min_clearance, [0.01, 0.05, 0.5])
    return {"p01": float(p01), "p05": float(p05), "p50": float(p50)}


def landing_figures(along: np.ndarray, across: np.ndarray) -> dict[str, Any]:
    """Moments along and across and the circular errors of one set of landings."""
    return {
        "landing_along_m": moments(along),
        "landing_cross_m": moments(across),
        **circular_errors(along, across),
    }


def clearance_band(times: np.ndarray, clearance: np.ndarray) -> dict[str, list[float]]:
    """The per-time band of eq. 18 over the samples: at each time (K,), the 5 % and 50 %
    quantiles of the flights' clearance (K, S) there, m."""
    p05, p50 = np.quantile(clearance, [0.05, 0.5], axis=1)
    return {
        "time_s": [round(float(t), 4) for t in times],
        "p05_m": [round(float(c), 4) for c in p05],
        "p50_m": [round(float(c), 4) for c in p50],
    }
