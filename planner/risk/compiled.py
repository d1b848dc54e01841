"""The Monte Carlo's step loop compiled: :func:`fly_steps` does what the numpy loop of
:mod:`planner.risk.simulate` does, for every column over a range of steps in one call.

Per column and step, as the reference: the air (planned wind + its error + the gusts),
the command (the plan's, or the tracker's from the noisy estimate), the predicted-impact
trigger (G of eq. 12 on eq. 18's plane), the mean 1/m of the release law (eqs. 8-11),
one RK4 step of the truth model (eq. 2 or 13 with eq. 6), the payload caught at its
release time, a gradual release's parcels, and eq. 18's clearance. The arithmetic is
:mod:`planner.sim.kernel`'s.

:func:`covers` is the one place that says when it applies: the terrain plane, the uniform
wind, no obstacles, and the truth model's numbers plain numbers. Everything else flies
the numpy reference, which stays the definition.

The numpy loop fires a predicted-impact column's catch at the step the trigger fires;
it gates the trigger on *any* column being armed, the kernel on the column itself: the
same flights, since a column's release is caught at the step it passes (the numpy
gate's extra catches find nothing to catch).
"""

from __future__ import annotations

import math
import os
from typing import TYPE_CHECKING, Any

import numpy as np
from numba import njit

from planner.risk.columns import IMPACT
from planner.sim.grid import StepGrid
from planner.sim.kernel import aboard, inverse_mass, landing, rk4_step, tracked
from planner.sim.trigger import ARM_S, WINDOW_S

if TYPE_CHECKING:
    from planner.risk.simulate import Run, Tracking

ENGINE_ENV = "FIREDROP_MC_ENGINE"
"""Set to ``numpy`` to fly every Monte Carlo with the numpy reference (default: compiled
where :func:`covers` says so)."""
_MEASURED = (0, 1, 2, 3, 5, 6)


def covers(grid: StepGrid) -> bool:
    """Whether the compiled loop flies ``grid``: terrain plane, uniform wind, no obstacles,
    plain-number truth model, and not switched off by ``FIREDROP_MC_ENGINE=numpy``."""
    flown = grid.flown
    plain = all(
        isinstance(v, float | int)
        for v in (
            flown.drag_vector,
            flown.motor_time_constant_s,
            flown.authority_thrust_n,
            flown.pitch_rate_max,
        )
    )
    return (
        plain
        and grid.ground is None
        and grid.wind is None
        and not grid.obstacles
        and os.environ.get(ENGINE_ENV, "compiled") != "numpy"
    )


@njit(cache=True)
def _catch(caught, c, release_time, t0, t1, before, after):
    """The payload's release state, interpolated at its release time within [t0, t1)."""
    if math.isnan(caught[0, c]) and release_time < t1:
        a = min(max((release_time - t0) / (t1 - t0), 0.0), 1.0)
        for i in range(6):
            r = _MEASURED[i]
            caught[i, c] = before[r] + a * (after[r] - before[r])


@njit(cache=True)
def _fire(k, c, m, times, scal, trigger, book, caught, rt, zp, z, delay):
    """The predicted-impact trigger of column ``c`` at step ``k`` (Run.trigger): its new
    release time."""
    t = times[k]
    if trigger[c] != IMPACT or not math.isinf(rt) or t < scal[2] - ARM_S:
        return rt
    aim = scal[3]
    now = landing(m[0], m[1], m[2], m[3], m[4], m[5], scal[0], scal[1])[0]
    before = book[5, c]
    tp = times[max(k - 1, 0)]
    crossed = math.nan
    if math.isfinite(before) and before < aim and now >= aim:
        crossed = tp + (aim - before) / (now - before) * (t - tp)
    late = t >= scal[2] + WINDOW_S
    if math.isfinite(crossed) or late or now >= aim:
        rt = (crossed if math.isfinite(crossed) else t) + delay
    book[5, c] = now
    if k > 0:
        _catch(caught, c, rt, times[k - 1], t, zp, z)
    return rt


@njit(cache=True)
def _parcel(c, t1, rt, col, book, gradual, xp, fp, za, zb, scal):
    """A gradual release's outflow over the step landed from the step's mean state."""
    left = aboard(t1, rt, col[7, c], col[9, c], gradual, xp, fp)
    lost = book[1, c] - left
    book[1, c] = left
    if lost > 0.0:
        px, vx, pz = 0.5 * (za[0] + zb[0]), 0.5 * (za[1] + zb[1]), 0.5 * (za[2] + zb[2])
        vz, py, vy = 0.5 * (za[3] + zb[3]), 0.5 * (za[5] + zb[5]), 0.5 * (za[6] + zb[6])
        along, across = landing(px, vx, pz, vz, py, vy, scal[0], scal[1])
        book[2, c] += lost
        book[3, c] += lost * along
        book[4, c] += lost * across


@njit(cache=True)
def _command(k, c, s, z, col, grid_u, noise, track, scal, tracking):
    """(theta_ref, total, f_y) and the estimate of column ``c`` at step ``k`` (the open
    loop: the plan's control, no estimate)."""
    if not tracking:
        f_y = grid_u[2, k]
        return (grid_u[0, k], math.hypot(grid_u[1, k], f_y), f_y), (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    m = (
        z[0] + noise[0, k, s] + col[10, c],
        z[1] + noise[1, k, s],
        z[2] + noise[2, k, s] + col[12, c],
        z[3] + noise[3, k, s],
        z[5] + noise[4, k, s] + col[11, c],
        z[6] + noise[5, k, s],
    )
    nominal, nominal_u, gains, nominal_mass = track
    limits = (scal[4], scal[5], scal[6], scal[7])
    return tracked(k, m, z[4], nominal, nominal_u, gains, nominal_mass, grid_u[2], limits), m


@njit(cache=True)
def _fly(k0, k1, times, dt, grid_u, scal, flown, sample, trigger, col, gusts, noise, track,
         tracking, gradual, xp, fp, zs, caught, book, clear_out, path_out, record):  # fmt: skip
    """Fly every column over steps k0..k1-1 in place (zs: z and z_prev, (2, 9, C); book:
    min clearance, aboard, parcels (3), prediction, release time; (7, C))."""
    for c in range(sample.size):
        s = sample[c]
        z = (zs[0, 0, c], zs[0, 1, c], zs[0, 2, c], zs[0, 3, c], zs[0, 4, c], zs[0, 5, c],
             zs[0, 6, c], zs[0, 7, c], zs[0, 8, c])  # fmt: skip
        zp = (zs[1, 0, c], zs[1, 1, c], zs[1, 2, c], zs[1, 3, c], zs[1, 4, c], zs[1, 5, c],
              zs[1, 6, c], zs[1, 7, c], zs[1, 8, c])  # fmt: skip
        rt, least = book[6, c], book[0, c]
        frame = (col[3, c], col[4, c], col[5, c])
        for k in range(k0, k1):
            t0, h, t1 = times[k], dt[k], times[k + 1]
            g = gusts[k]
            air = (col[0, c] + g[0, s], col[1, c] + g[1, s], col[2, c] + g[2, s])
            u, m = _command(k, c, s, z, col, grid_u, noise, track, scal, tracking)
            if tracking:
                rt = _fire(k, c, m, times, scal, trigger, book, caught, rt, zp, z, col[8, c])
            im = inverse_mass(t0, h, rt, col[7, c], col[6, c], col[9, c], gradual, xp, fp)
            zn = rk4_step(z, h, (u[0], u[2]), u[1], air, frame, im, flown)
            _catch(caught, c, rt, t0, t1, z, zn)
            if gradual:
                _parcel(c, t1, rt, col, book, gradual, xp, fp, z, zn, scal)
            clearance = zn[2] - scal[0] * zn[0] - scal[1] * zn[5]
            clear_out[k - k0, c] = clearance
            if math.isnan(least) or math.isnan(clearance):
                least = math.nan
            elif clearance < least:
                least = clearance
            if record:
                for r in range(9):
                    path_out[k - k0, r, c] = zn[r]
            zp, z = z, zn
        for r in range(9):
            zs[0, r, c], zs[1, r, c] = z[r], zp[r]
        book[0, c], book[6, c] = least, rt


def fly_steps(
    run: Run, steps: range, tracking: Tracking | None, path: list | None, gusts: np.ndarray
) -> None:
    """Steps ``steps`` of ``run`` (as :func:`planner.risk.simulate._fly_steps`), compiled;
    ``gusts`` (M, 3, samples) at the steps' starts."""
    if steps.step != 1:
        raise ValueError(f"the compiled loop flies consecutive steps, not step {steps.step}")
    k0, k1 = steps.start, max(steps.stop, steps.start)
    if k1 == k0:
        return
    grid, cols, law = run.grid, run.cols, run.law
    n = cols.count
    zs = np.ascontiguousarray(np.stack([run.z, run.z_prev]), dtype=float)
    book = np.vstack(
        [run.min_clearance, run.aboard, run.parcels, run.prediction, run.release_time]
    ).astype(float)
    caught = np.ascontiguousarray(run.caught, dtype=float)
    clear_out = np.empty((k1 - k0, n))
    path_out = np.empty((k1 - k0 if path is not None else 0, 9, n))
    kernel: Any = _fly  # numba's Dispatcher types no arguments
    kernel(k0, k1, *_grid_arrays(grid), _scalars(grid, tracking), _flown(grid),
         np.asarray(cols.sample, dtype=np.int64), np.asarray(cols.trigger, dtype=np.int64),
         _column_arrays(grid, cols, law), np.ascontiguousarray(gusts, dtype=float),
         *_tracking_arrays(cols, tracking), law.gradual, *_law_arrays(law),
         zs, caught, book, clear_out, path_out, path is not None)  # fmt: skip
    run.z, run.z_prev, run.caught = zs[0], zs[1], caught
    run.min_clearance, run.aboard, run.parcels = book[0], book[1], book[2:5]
    run.prediction, run.release_time = book[5], book[6]
    run.clearances.extend(clear_out)
    if path is not None:
        path.extend(path_out)


def _grid_arrays(grid: StepGrid) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    u = np.vstack([grid.theta_ref, grid.thrust_in_plane, grid.lateral_force]).astype(float)
    return np.asarray(grid.times, dtype=float), np.asarray(grid.dt, dtype=float), u


def _scalars(grid: StepGrid, tracking: Tracking | None) -> np.ndarray:
    """rise, side slope, t_rel, aim, the tracker's thrust limit, floor, k_p, k_d."""
    aim = limit = kp = kd = 0.0
    if tracking is not None:
        aim, limit = tracking.aim_px, tracking.thrust_limit
        kp, kd = tracking.gains.lateral_kp, tracking.gains.lateral_kd
    values = (grid.plane.rise, grid.side_slope, grid.release_time, aim, limit, grid.min_thrust)
    return np.array([*values, kp, kd], dtype=float)


def _flown(grid: StepGrid) -> tuple[float, float, float, float]:
    f = grid.flown
    return (
        float(f.drag_vector),
        float(f.motor_time_constant_s),
        float(f.authority_thrust_n),
        float(f.pitch_rate_max),
    )


def _column_arrays(grid: StepGrid, cols: Any, law: Any) -> np.ndarray:
    """(13, C): the uniform wind + its error (3), k, K_theta, thrust scale, vehicle and
    payload mass, release delay, the outflow's time scale (floored), the bias (3)."""
    p, e = grid.plane, cols.wind_error
    wind = [p.wind_along + e[0], p.wind_across + e[1], p.wind_vertical + e[2]]
    a = cols.airframe
    scale = (
        np.maximum(law.time_scale(cols.payload_mass, law.planned_payload_kg), 1e-12)
        if law.gradual
        else np.ones(cols.count)
    )
    rows = [*wind, a.drag_k, a.pitch_gain, a.thrust_scale, cols.vehicle_mass]
    rows += [cols.payload_mass, cols.release_delay, scale, *cols.bias]
    return np.vstack(np.broadcast_arrays(*rows)).astype(float)


def _tracking_arrays(cols: Any, tracking: Tracking | None) -> tuple:
    """The estimate's noise (6, M+1, S) and (nominal, nominal_u, gains, nominal_mass);
    placeholders of the same types for the open loop (one compiled signature)."""
    if tracking is None:
        track = (np.zeros((1, 5)), np.zeros((2, 1)), np.zeros((1, 2, 5)), np.zeros(1))
        return np.zeros((6, 1, 1)), track, False
    noise = np.ascontiguousarray(cols.draws.navigation_noise, dtype=float)
    track = (
        np.ascontiguousarray(tracking.nominal, dtype=float),
        np.ascontiguousarray(tracking.nominal_u, dtype=float),
        np.ascontiguousarray(tracking.gains.in_plane, dtype=float),
        np.ascontiguousarray(tracking.nominal_mass, dtype=float),
    )
    return noise, track, True


def _law_arrays(law: Any) -> tuple[np.ndarray, np.ndarray]:
    return np.asarray(law.elapsed_s, dtype=float), np.asarray(law.share_left, dtype=float)
