"""The tracker: a time-varying LQR about the plan, as a flight stack would fly it.

The discrete dynamics of one simulation step, the RK4 step F of eq. 16 on
eq. 13 with eq. 6 (:func:`planner.sim.plane.in_plane_step`), are linearised
along the nominal flight by central finite differences, all steps at once:
``dx[k+1] = A_k dx[k] + B_k du[k]`` with x = (p_x, v_x, p_z, v_z, theta) and
u = (theta_ref, in-plane thrust). A backward Riccati recursion gives one gain
per step, ``du = -K_k (x_measured - x_nominal)``. The weights follow Bryson's
rule (1 / the largest acceptable deviation squared), scaled by the step so
that stages with different steps weigh time alike.

Across the track the vehicle is a double integrator held by the roll; its
continuous LQR with the same Bryson weights has the closed form
``k_p = sigma_a / sigma_p``, ``k_d = sqrt(sigma_a^2 / sigma_v^2 + 2 k_p)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.sim.plane import Air, in_plane_step

# Finite-difference steps of (p_x, v_x, p_z, v_z, theta, theta_ref, thrust).
_STEPS = np.array([1e-4, 1e-4, 1e-4, 1e-4, 1e-6, 1e-6, 1e-4])


@dataclass(frozen=True)
class TrackerWeights:
    """Bryson's largest acceptable deviations of the tracker's cost, and its thrust limit.

    The figures are the tuning of docs/risk.md ("Tracker"). Height is held
    tighter than the position along the track: the plan flies at full thrust
    on the clearance bound, and chasing the along-track position costs height.
    ``thrust_limit_n`` None is the plan's usable thrust (f_th bar); the
    motors' reserve above it is the tracker's only if set.
    """

    along_m: float = 2.0
    along_velocity_mps: float = 2.0
    height_m: float = 0.3
    vertical_velocity_mps: float = 0.3
    across_m: float = 0.5
    across_velocity_mps: float = 0.5
    pitch_rad: float = 0.3
    pitch_ref_rad: float = 0.2
    thrust_n: float = 4.0
    terminal_factor: float = 1.0
    thrust_limit_n: float | None = None


@dataclass(frozen=True)
class Gains:
    """Per-step LQR gains (M, 2, 5) in the plane, and the lateral k_p (1/s^2), k_d (1/s)."""

    in_plane: np.ndarray
    lateral_kp: float
    lateral_kd: float


def linearise(
    x: np.ndarray,
    u: np.ndarray,
    dt: np.ndarray,
    mass: np.ndarray,
    drag_k,
    pitch_gain,
    air: Air,
    vector: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """A (M, 5, 5), B (M, 5, 2) of F at the nominal x (5, M), u (2, M), with the plan's drag
    (``vector`` 1: eq. 2)."""
    m = x.shape[1]
    z = np.vstack([x, u])
    plus = np.repeat(z[:, None, :], 7, axis=1) + np.eye(7)[:, :, None] * _STEPS[:, None, None]
    minus = 2.0 * z[:, None, :] - plus
    both = np.concatenate([plus, minus], axis=1).reshape(7, 14 * m)
    tile = np.tile
    moved = in_plane_step(
        both[:5],
        both[5:],
        tile(dt, 14),
        tile(mass, 14),
        drag_k,
        pitch_gain,
        Air(tile(air.along, 14), tile(air.across, 14), tile(air.vertical, 14)),
        vector,
    ).reshape(5, 2, 7, m)
    jac = (moved[:, 0] - moved[:, 1]) / (2.0 * _STEPS[None, :, None])
    jac = jac.transpose(2, 0, 1)  # (M, 5, 7)
    return jac[:, :, :5], jac[:, :, 5:]


def riccati(a: np.ndarray, b: np.ndarray, dt: np.ndarray, weights: TrackerWeights) -> np.ndarray:
    """Gains K_k (M, 2, 5) of the finite-horizon discrete LQR (backward Riccati); the
    reference of :func:`riccati_compiled`."""
    q, r, p = _cost(weights)
    gains = np.empty((len(dt), 2, 5))
    for k in range(len(dt) - 1, -1, -1):
        ak, bk = a[k], b[k]
        pb = p @ bk
        gain = np.linalg.solve(r * dt[k] + bk.T @ pb, pb.T @ ak)
        p = q * dt[k] + ak.T @ p @ (ak - bk @ gain)
        p = 0.5 * (p + p.T)  # keeps the recursion symmetric against rounding
        gains[k] = gain
    return gains


def riccati_compiled(
    a: np.ndarray, b: np.ndarray, dt: np.ndarray, weights: TrackerWeights
) -> np.ndarray:
    """:func:`riccati` as one compiled sweep (:mod:`planner.sim.lqr_kernel`, imported here:
    numba's import is not part of ``import planner``)."""
    from planner.sim.lqr_kernel import riccati_sweep

    q, r, p = _cost(weights)
    c = np.ascontiguousarray  # the one layout the sweep is compiled for
    return riccati_sweep(c(a, dtype=float), c(b, dtype=float), c(dt, dtype=float), q, r, p)


def _cost(weights: TrackerWeights) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Q and R of Bryson's rule (per second: the sweep scales them by the step) and the
    terminal P."""
    w = weights
    q = np.diag(
        1.0
        / np.array(
            [w.along_m, w.along_velocity_mps, w.height_m, w.vertical_velocity_mps, w.pitch_rad]
        )
        ** 2
    )
    r = np.diag(1.0 / np.array([w.pitch_ref_rad, w.thrust_n]) ** 2)
    return q, r, w.terminal_factor * q


def lateral_gains(weights: TrackerWeights, mass_kg: float) -> tuple[float, float]:
    """(k_p, k_d) of the double integrator's continuous LQR (acceleration per m, per m/s)."""
    sigma_a = weights.thrust_n / mass_kg
    kp = sigma_a / weights.across_m
    kd = math.sqrt((sigma_a / weights.across_velocity_mps) ** 2 + 2.0 * kp)
    return kp, kd


def tracker_gains(
    x: np.ndarray,
    u: np.ndarray,
    dt: np.ndarray,
    mass: np.ndarray,
    drag_k: float,
    pitch_gain: float,
    air: Air,
    weights: TrackerWeights,
    vector: float = 0.0,
    compiled: bool = False,
) -> Gains:
    """The tracker about the nominal flight x (5, M), u (2, M) with nominal masses (M,)
    and the plan's drag (``vector`` 1: eq. 2); ``compiled``: the Riccati sweep of
    :func:`riccati_compiled` (the same gains)."""
    a, b = linearise(x, u, dt, mass, drag_k, pitch_gain, air, vector)
    kp, kd = lateral_gains(weights, float(np.mean(mass)))
    sweep = riccati_compiled if compiled else riccati
    return Gains(sweep(a, b, dt, weights), kp, kd)
