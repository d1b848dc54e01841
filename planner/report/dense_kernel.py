"""The dense trajectory's RK4 substeps as compiled code: every interval, one call.

The same arithmetic, in the same order, as :func:`planner.report.trajectory.dense_reference`
(numpy, all intervals at once): eq. 13's per-axis drag or eq. 2's vector drag on the
airspeed in plane T, eq. 7's in-plane thrust limit, eqs. 6 and 13's derivative and the
classical RK4 step (the F of eq. 16), per interval and substep on scalars, so that the
numbers are the reference's to the bit (``math.sin``/``math.cos`` are libm's, as numpy's
float64 sin and cos are on this machine: tests/planner/report/test_dense_kernel.py).

It covers the uniform wind and the release models whose mass variable is the mass and
whose rate is a constant of the model (immediate: 0, pump: -Q of eq. 8), and the bucket's
s = sqrt(payload) of eq. 11; a wind profile's air at each height (and any other release
model) stays on the numpy reference, which :func:`planner.report.trajectory.dense` chooses.

Every compiled function is in this one module and reads no other module's globals but
its own constants: numba's cache (``cache=True``) is keyed by this file's text alone.
No fast-math licence at all (not even "contract"): a fused multiply-add rounds once where
numpy rounds twice, and the point is numpy's numbers.
"""

from __future__ import annotations

import math
import time

import numba
import numpy as np

_G = 9.80665
"""planner.model.constants.GRAVITY_MPS2 (m/s^2)."""
_FLOOR = 1e-4
"""planner.model.dynamics.AIRSPEED_FLOOR_M2_S2 (m^2/s^2)."""
_LIMIT_FLOOR = 1e-9
"""planner.report.manoeuvre.Manoeuvre.in_plane_limit's floor under the root (N^2)."""


def _njit(entry: bool):
    """numba.njit cached on disk where a cache directory is writable (else in memory at
    the first call); numpy's division semantics (inf, nan, no exception); no reference
    counting (the kernel allocates nothing: it writes its caller's arrays)."""
    options: dict = {"error_model": "numpy", "_nrt": False}
    options.update({"nogil": True} if entry else {"inline": "always"})

    def wrap(f):
        try:
            return numba.njit(cache=True, **options)(f)
        except RuntimeError:
            return numba.njit(**options)(f)

    return wrap


@_njit(entry=False)
def _rhs(vx, vz, theta, m, theta_ref, share, params):
    """(dv_x/dt, dv_z/dt, dtheta/dt) of one interval's state (eqs. 2/13, 6, 7), as
    trajectory.dense_reference's ``rhs`` computes them. ``params``: k, K_theta, the wind
    along, across and vertical, the drag vector (0 eq. 13, 1 eq. 2), f_th c_th of eq. 7
    with eq. 13 and f_th bar."""
    k, gain, wa, wc, wv, vector = params[0], params[1], params[2], params[3], params[4], params[5]
    a0, a1, a2 = vx - wa, -wc, vz - wv  # dynamics.plane_air
    if vector == 0.0:  # dynamics.drag_forces, eq. 13
        f0, f1, f2 = k * a0 * abs(a0), k * a1 * abs(a1), k * a2 * abs(a2)
        limit = params[6]  # in_plane_limit's constant thrust_limit
    else:  # eq. 2, in drag_forces' general form (the same roundings)
        speed = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2 + _FLOOR)
        w = 1.0 - vector
        f0 = k * a0 * (w * abs(a0) + vector * speed)
        f1 = k * a1 * (w * abs(a1) + vector * speed)
        f2 = k * a2 * (w * abs(a2) + vector * speed)
        f, drag = params[7], abs(f1)
        room = f * f - drag * drag
        # np.maximum's: nan stays nan (Python's max would give the floor).
        limit = math.sqrt(room if room >= _LIMIT_FLOOR or room != room else _LIMIT_FLOOR)
    thrust = share * limit
    ax = (thrust * math.sin(theta) - f0) / m
    felt = (thrust * math.cos(theta) - f2) / m  # g_f of eq. 11 (release.bucket's felt_gravity)
    return ax, felt - _G, gain * (theta_ref - theta), felt


@_njit(entry=False)
def _stage(vx, vz, theta, a, i, theta_ref, share, rate, params, out):
    """out = dX/dt at (v_x, v_z, theta) and mass variable a of interval i; returns its
    da/dt: ``rate[i]``, or nan for the bucket's s = sqrt(payload) (``params[8:]``: the
    vehicle's mass, the hole's and the bucket's areas, the fluid's density), whose mass
    is M + s^2 and whose -ds/dt is eq. 11's (release.bucket's dense_mass, dense_rate)."""
    bucket = math.isnan(rate[i])
    m = params[8] + a * a if bucket else a
    ax, az, dth, felt = _rhs(vx, vz, theta, m, theta_ref[i], share[i], params)
    out[0], out[1], out[2], out[3], out[4] = vx, ax, vz, az, dth
    if not bucket:
        return rate[i]
    g_f = 0.5 * (felt + math.sqrt(felt * felt + 1e-4))  # bucket_sqrt_rate's smooth floor
    return -(0.5 * params[9] * math.sqrt(2.0 * params[11] * g_f / params[10]))


@_njit(entry=False)
def _moved(x, a, h, d, q):
    """(v_x, v_z, theta, a) at x + h d, a + h q (the positions are not needed: the wind
    is uniform)."""
    return x[1] + h * d[1], x[3] + h * d[3], x[4] + h * d[4], a + h * q


@_njit(entry=True)
def integrate(x0, a0, h, theta_ref, share, rate, params, states, derivatives, aug, work):
    """RK4 from each interval's node x0 (n, 5), a0 (n,) in S substeps of h (n,) s:
    ``states`` (n, S+1, 5), ``derivatives`` (n, S+1, 5), ``aug`` (n, S+1) written;
    ``rate`` (n,) the mass variable's constant rate (nan: the bucket's); ``work`` (4, 5)
    scratch."""
    n, steps = states.shape[0], states.shape[1] - 1
    k1, k2, k3, k4 = work[0], work[1], work[2], work[3]
    for i in range(n):
        x = states[i, 0]
        for r in range(5):
            x[r] = x0[i, r]
        a, hi = a0[i], h[i]
        aug[i, 0] = a
        for j in range(steps):
            # The reference's x + (0.5 h) k, a + (0.5 h) q, then x + (h / 6) (...).
            q1 = _stage(x[1], x[3], x[4], a, i, theta_ref, share, rate, params, k1)
            half = 0.5 * hi
            vx, vz, th, m = _moved(x, a, half, k1, q1)
            q2 = _stage(vx, vz, th, m, i, theta_ref, share, rate, params, k2)
            vx, vz, th, m = _moved(x, a, half, k2, q2)
            q3 = _stage(vx, vz, th, m, i, theta_ref, share, rate, params, k3)
            vx, vz, th, m = _moved(x, a, hi, k3, q3)
            q4 = _stage(vx, vz, th, m, i, theta_ref, share, rate, params, k4)
            sixth, nxt = hi / 6.0, states[i, j + 1]
            for r in range(5):
                derivatives[i, j, r] = k1[r]
                nxt[r] = x[r] + sixth * (k1[r] + 2 * k2[r] + 2 * k3[r] + k4[r])
            a = a + sixth * (q1 + 2 * q2 + 2 * q3 + q4)
            aug[i, j + 1] = a
            x = nxt
        _stage(x[1], x[3], x[4], a, i, theta_ref, share, rate, params, k1)
        for r in range(5):
            derivatives[i, steps, r] = k1[r]


def run(x0, a0, h, theta_ref, share, rate, params, substeps: int):
    """(states, derivatives, aug) of :func:`integrate` in new arrays."""
    n = len(x0)
    states = np.empty((n, substeps + 1, 5))
    derivatives = np.empty((n, substeps + 1, 5))
    aug = np.empty((n, substeps + 1))
    f = np.ascontiguousarray
    integrate(
        f(x0, dtype=float),
        f(a0, dtype=float),
        f(h, dtype=float),
        f(theta_ref, dtype=float),
        f(share, dtype=float),
        f(rate, dtype=float),
        np.asarray(params, dtype=float),
        states,
        derivatives,
        aug,
        np.empty((4, 5)),
    )
    return states, derivatives, aug


def warm_up() -> float:
    """Compile (or load from numba's cache) :func:`integrate` for the types every plan
    passes, on one interval of one substep; returns the seconds it took (a worker's first
    plan, or an executor's first re-plan, then does not pay it)."""
    started = time.perf_counter()
    one = np.ones(1)
    params = (0.1, 5.0, 0.0, 0.0, 0.0, 1.0, 30.0, 30.0, 3.0, 0.0, 1.0, 0.0)
    run(np.ones((1, 5)), one, one * 0.01, one * 0.1, one * 0.5, one * 0.0, params, 1)
    return time.perf_counter() - started
