"""The Monte Carlo's step loop as compiled code: every column over a range of steps, one call.

The same arithmetic as the numpy reference (:mod:`planner.sim.truth`'s RK4 step of
eq. 2 or eq. 13 with eq. 6 and the roll, :mod:`planner.sim.mass`'s mean 1/m,
:mod:`planner.sim.trigger`'s predicted impact on eq. 12's G, eq. 18's clearance), written
per column on scalars and compiled by numba (``cache=True``: compiled once per machine,
then loaded). It covers the terrain plane and the uniform wind only; the caller
(:mod:`planner.risk.compiled`) decides when it applies.

The columns are independent once the shared part of a flight is split off, so the loop
runs over columns outside and steps inside, the state held in registers.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planner.model.constants import GRAVITY_MPS2
from planner.model.dynamics import AIRSPEED_FLOOR_M2_S2

_G = GRAVITY_MPS2
_FLOOR = AIRSPEED_FLOOR_M2_S2
_HALF_PI = 0.5 * math.pi


@njit(cache=True)
def _minimum(a: float, b: float) -> float:
    """np.minimum: nan if either is nan."""
    if math.isnan(a) or math.isnan(b):
        return math.nan
    return a if a < b else b


@njit(cache=True)
def _clip(a: float, lo: float, hi: float) -> float:
    return min(max(a, lo), hi)


@njit(cache=True)
def _derivative(vx, vz, theta, vy, fy, thrust, cmd, air, frame, im, flown):
    """dz/dt of rows 0-7 (planner.sim.truth.derivative) for one column; ``cmd`` (theta_ref,
    f_y target), ``air`` (along, across, vertical), ``frame`` (k, K_theta, thrust scale),
    ``flown`` (drag vector, tau, F_a, rate limit)."""
    k, gain = frame[0], frame[1]
    a0, a1, a2 = vx - air[0], vy - air[1], vz - air[2]
    vector = flown[0]
    if vector == 1.0:
        speed = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2 + _FLOOR)
        dx, dy, dz = k * a0 * speed, k * a1 * speed, k * a2 * speed
    elif vector == 0.0:
        dx, dy, dz = k * a0 * abs(a0), k * a1 * abs(a1), k * a2 * abs(a2)
    else:  # eq. 13 and eq. 2 blended (drag_forces' general form)
        speed = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2 + _FLOOR)
        w = 1.0 - vector
        dx = k * a0 * (w * abs(a0) + vector * speed)
        dy = k * a1 * (w * abs(a1) + vector * speed)
        dz = k * a2 * (w * abs(a2) + vector * speed)
    in_plane = math.sqrt(max(thrust * thrust - fy * fy, 0.0))
    at = flown[2]
    share = _clip(thrust / max(at, 1e-12), 0.0, 1.0) if at > 0.0 else 1.0
    rate = share * _clip(gain * (cmd[0] - theta), -flown[3], flown[3])
    return (
        vx,
        (in_plane * math.sin(theta) - dx) * im,
        vz,
        (in_plane * math.cos(theta) - dz) * im - _G,
        rate,
        vy,
        (fy - dy) * im,
        share * gain * (frame[2] * cmd[1] - fy),
    )


@njit(cache=True)
def _thrust_at(start, target, elapsed, tau):
    """planner.model.airframe.thrust_response: the motors' lag, exact."""
    if tau > 0.0:
        return target + (start - target) * math.exp(-elapsed / max(tau, 1e-12))
    return target


@njit(cache=True)
def _stage(x, h, d):
    return (
        x[0] + h * d[0],
        x[1] + h * d[1],
        x[2] + h * d[2],
        x[3] + h * d[3],
        x[4] + h * d[4],
        x[5] + h * d[5],
        x[6] + h * d[6],
        x[7] + h * d[7],
    )


@njit(cache=True)
def rk4_step(z, dt, cmd, total, air, frame, im, flown):
    """planner.sim.truth.step for one column: z (9-tuple) -> the next z (9-tuple)."""
    target = frame[2] * total
    tau = flown[1]
    start = z[8] if tau > 0.0 else target
    f0 = _thrust_at(start, target, 0.0, tau)
    fh = _thrust_at(start, target, 0.5 * dt, tau)
    f1 = _thrust_at(start, target, dt, tau)
    x = (z[0], z[1], z[2], z[3], z[4], z[5], z[6], z[7])
    k1 = _derivative(x[1], x[3], x[4], x[6], x[7], f0, cmd, air, frame, im, flown)
    s = _stage(x, 0.5 * dt, k1)
    k2 = _derivative(s[1], s[3], s[4], s[6], s[7], fh, cmd, air, frame, im, flown)
    s = _stage(x, 0.5 * dt, k2)
    k3 = _derivative(s[1], s[3], s[4], s[6], s[7], fh, cmd, air, frame, im, flown)
    s = _stage(x, dt, k3)
    k4 = _derivative(s[1], s[3], s[4], s[6], s[7], f1, cmd, air, frame, im, flown)
    c = dt / 6.0
    return (
        x[0] + c * (k1[0] + 2.0 * (k2[0] + k3[0]) + k4[0]),
        x[1] + c * (k1[1] + 2.0 * (k2[1] + k3[1]) + k4[1]),
        x[2] + c * (k1[2] + 2.0 * (k2[2] + k3[2]) + k4[2]),
        x[3] + c * (k1[3] + 2.0 * (k2[3] + k3[3]) + k4[3]),
        x[4] + c * (k1[4] + 2.0 * (k2[4] + k3[4]) + k4[4]),
        x[5] + c * (k1[5] + 2.0 * (k2[5] + k3[5]) + k4[5]),
        x[6] + c * (k1[6] + 2.0 * (k2[6] + k3[6]) + k4[6]),
        x[7] + c * (k1[7] + 2.0 * (k2[7] + k3[7]) + k4[7]),
        f1,
    )


@njit(cache=True)
def _interp(x, xp, fp):
    """np.interp(x, xp, fp, left=1.0, right=0.0), its branches in numpy's order."""
    n = len(xp)
    if x < xp[0]:
        return 1.0
    if x > xp[n - 1]:
        return 0.0
    if x == xp[n - 1]:
        return fp[n - 1]
    j = np.searchsorted(xp, x, side="right") - 1
    if x == xp[j]:
        return fp[j]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    out = slope * (x - xp[j]) + fp[j]
    if math.isnan(out):
        out = slope * (x - xp[j + 1]) + fp[j + 1]
    return out


@njit(cache=True)
def aboard(t, release_time, payload, scale, gradual, xp, fp):
    """planner.sim.mass.ReleaseLaw.aboard for one column (``scale``: the time scale, floored)."""
    elapsed = t - release_time
    if not gradual:
        return payload if elapsed < 0.0 else 0.0
    return payload * _interp(elapsed / scale, xp, fp)


@njit(cache=True)
def inverse_mass(t0, dt, release_time, payload, vehicle, scale, gradual, xp, fp):
    """planner.sim.mass.ReleaseLaw.inverse_mass: the step's mean 1/m (1/kg)."""
    if not gradual:
        loaded = _clip((release_time - t0) / dt, 0.0, 1.0)
        return loaded / (vehicle + payload) + (1.0 - loaded) / vehicle
    return 1.0 / (vehicle + aboard(t0 + 0.5 * dt, release_time, payload, scale, gradual, xp, fp))


@njit(cache=True)
def landing(px, vx, pz, vz, py, vy, rise, side):
    """planner.sim.payload_flight.ideal_landing on the plane (G of eq. 12): (along, across)."""
    height = pz - rise * px - side * py
    closing = vz - rise * vx - side * vy
    disc = closing * closing + 2.0 * _G * height
    t = (closing + math.sqrt(max(disc, 0.0))) / _G
    return px + vx * t, py + vy * t


@njit(cache=True)
def tracked(k, m, pitch, nominal, nominal_u, gains, nominal_mass, lateral, limits):
    """planner.risk.simulate._tracked for one column: (theta_ref, total, f_y); ``m`` the
    estimate (6-tuple), ``limits`` (usable thrust, floor, k_p, k_d)."""
    e = (m[0] - nominal[k, 0], m[1] - nominal[k, 1], m[2] - nominal[k, 2])
    e = (e[0], e[1], e[2], m[3] - nominal[k, 3], pitch - nominal[k, 4])
    u = [0.0, 0.0]
    for i in range(2):
        acc = 0.0
        for j in range(5):
            acc += gains[k, i, j] * e[j]
        u[i] = nominal_u[i, k] - acc
    usable = limits[0]
    theta_ref = _clip(u[0], -_HALF_PI, _HALF_PI)
    in_plane = _clip(u[1], 0.0, usable)
    across = nominal_mass[k] * (limits[2] * m[4] + limits[3] * m[5])
    f_y = _clip(lateral[k] - across, -usable, usable)
    total = _clip(math.hypot(in_plane, f_y), min(limits[1], usable), usable)
    return theta_ref, total, f_y
