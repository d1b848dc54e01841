"""Dryden turbulence, MIL-F-8785C / MIL-HDBK-1797 low-altitude form, sampled over flights.

Below 1000 ft the specification gives, with h the height in feet and W20 the
wind speed at 20 ft:

- length scales ``L_w = h`` and ``L_u = L_v = h / (0.177 + 0.000823 h)^1.2`` (ft);
- intensities ``sigma_w = 0.1 W20`` and
  ``sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4``;
- the forming filters, with V the airspeed and T = L / V:
  ``H_u = sigma_u sqrt(2 T / pi) / (1 + T s)`` (first order) and
  ``H_v = sigma_v sqrt(T / pi) (1 + sqrt(3) T s) / (1 + T s)^2`` (second order;
  H_w alike with L_w and sigma_w).

The specification holds from 10 ft up, so lower heights are taken as 10 ft.
u is along the track (x_T), v across it (y_T), w vertical: at low altitude
sigma_u = sigma_v and the length scales are alike, so aligning u with the
track rather than with the mean wind changes little.

The filters run on the plan's nominal airspeed and height (the same for all
samples, so the coefficients are scalars per knot) on a fixed time grid of
knots; the second-order filters as a unit-variance Ornstein-Uhlenbeck stage
x1 feeding a first-order lag x2, whose output x2 + sqrt(3) (x1 - x2) has
variance 2 (its spectrum integrates to 2), hence the 1/sqrt(2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FT_M = 0.3048
"""One foot in metres (the specification is written in feet)."""
MIN_HEIGHT_FT = 10.0
"""The low-altitude form holds from 10 ft (MIL-HDBK-1797)."""
MIN_AIRSPEED_MPS = 1.0
"""Floor of V in T = L / V: a hovering vehicle still sees the turbulence evolve."""
KNOT_STEP_S = 0.1
"""Gusts are drawn every 0.1 s and interpolated: the shortest T here is about 0.5 s."""


@dataclass(frozen=True)
class DrydenScales:
    """Length scales (m) and intensities (m/s) of u, v, w at one or more heights."""

    length_u_m: np.ndarray
    length_w_m: np.ndarray
    sigma_u_mps: np.ndarray
    sigma_w_mps: np.ndarray


def low_altitude_scales(height_m, wind_20ft_mps: float) -> DrydenScales:
    """L and sigma of the MIL-F-8785C low-altitude Dryden model (v as u)."""
    h_ft = np.maximum(np.asarray(height_m, dtype=float) / FT_M, MIN_HEIGHT_FT)
    base = 0.177 + 0.000823 * h_ft
    sigma_w = 0.1 * wind_20ft_mps * np.ones_like(h_ft)
    return DrydenScales(
        length_u_m=h_ft / base**1.2 * FT_M,
        length_w_m=h_ft * FT_M,
        sigma_u_mps=sigma_w / base**0.4,
        sigma_w_mps=sigma_w,
    )


def gust_knots(
    knot_times: np.ndarray,
    airspeed_mps: np.ndarray,
    height_m: np.ndarray,
    wind_20ft_mps: float,
    drive: np.ndarray,
    start: np.ndarray,
) -> np.ndarray:
    """Gusts (u, v, w) at the knots, shape (3, knots, samples).

    ``airspeed_mps`` and ``height_m`` are the nominal values at the knots.
    ``drive`` (3, knots, samples) and ``start`` (2, samples) are standard
    normal: the white noise into the u, v and w filters, and the stationary
    start of the v and w filters' second state.
    """
    if wind_20ft_mps <= 0.0:
        return np.zeros_like(drive)
    scales = low_altitude_scales(height_m, wind_20ft_mps)
    speed = np.maximum(airspeed_mps, MIN_AIRSPEED_MPS)
    dt = np.diff(knot_times, prepend=knot_times[0])
    u = _first_order(dt, scales.length_u_m / speed, drive[0])
    v = _second_order(dt, scales.length_u_m / speed, start[0], drive[1])
    w = _second_order(dt, scales.length_w_m / speed, start[1], drive[2])
    return np.stack(
        [
            u * scales.sigma_u_mps[:, None],
            v * scales.sigma_u_mps[:, None],
            w * scales.sigma_w_mps[:, None],
        ]
    )


def _first_order(dt: np.ndarray, time_constant: np.ndarray, noise: np.ndarray) -> np.ndarray:
    """A unit-variance OU process at the knots, started stationary (exact steps)."""
    a = np.exp(-dt / time_constant)
    b = np.sqrt(1.0 - a * a)
    out = np.empty_like(noise)
    out[0] = noise[0]
    for j in range(1, len(dt)):
        out[j] = a[j] * out[j - 1] + b[j] * noise[j]
    return out


def _second_order(
    dt: np.ndarray, time_constant: np.ndarray, start: np.ndarray, drive: np.ndarray
) -> np.ndarray:
    """The unit-variance output of (1 + sqrt(3) T s) / (1 + T s)^2 on white noise.

    x1 is the OU stage, x2 its lag; stationary, x2 has variance 1/2 and
    covariance 1/2 with x1, so x2 starts at (x1 + start) / 2 (``start`` (samples,)).
    """
    x1 = _first_order(dt, time_constant, drive)
    x2 = np.empty_like(x1)
    x2[0] = 0.5 * (x1[0] + start)
    a = np.exp(-dt / time_constant)
    for j in range(1, len(dt)):
        # x1 held over the knot step: the lag's exact response to a constant input.
        x2[j] = a[j] * x2[j - 1] + (1.0 - a[j]) * x1[j - 1]
    return (x2 + np.sqrt(3.0) * (x1 - x2)) / np.sqrt(2.0)
