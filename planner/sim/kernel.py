"""The Monte Carlo's step loop as compiled code: every column over a range of steps, one call.

The same arithmetic as the numpy reference, per column and step: the air (planned wind +
its error + the gusts), the command (the plan's, or the tracker's from the noisy
estimate), the predicted-impact trigger (G of eq. 12 on eq. 18's plane), the mean 1/m of
the release law (eqs. 8-11, :mod:`planner.sim.mass`), one RK4 step of the truth model
(eq. 2 or 13 with eq. 6 and the roll, :mod:`planner.sim.truth`), the payload caught at its
release time, a gradual release's parcels, and eq. 18's clearance
(:mod:`planner.risk.simulate`'s ``Run``). Written on scalars and compiled by numba. It
covers the terrain plane and the uniform wind only; :mod:`planner.risk.compiled` packs
the arrays and decides when it applies.

Every compiled function is in this one module and reads no other module's globals:
numba's cache (``cache=True``: compiled once per machine, then loaded) is keyed by the
text of the file a function is in, not by what it calls, so a callee elsewhere could
change under a stale cache.

The columns are independent once the shared part of a flight is split off; each step
is three passes over them, the middle one (the RK4 step of every column) free of
branches and calls so that LLVM vectorises it, sin and cos included (:func:`sincos`). The numpy loop
gates the trigger on *any* column being armed, this loop on the column itself: the same
flights, since a column's release is caught at the step it passes (the numpy gate's
extra catches find nothing to catch).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from llvmlite import binding

# The RK4 pass over the columns reads and writes rows of three arrays that numba cannot
# prove apart, so LLVM vectorises it only behind run-time overlap checks, more than its
# default of 128 allows ("too many memory checks needed"); the checks run once a step.
# Process-wide, read when a function is compiled (a cached kernel keeps its vector code).
binding.set_option("firedrop", "-vectorize-memory-check-threshold=1024")

# The reference's constants, written here: numba's cache is keyed by this file's text
# alone, so a constant imported from another module could change under a stale cache
# (tests/planner/risk/test_compiled.py checks these against their sources).
_G = 9.80665
"""planner.model.constants.GRAVITY_MPS2 (m/s^2)."""
_FLOOR = 1e-4
"""planner.model.dynamics.AIRSPEED_FLOOR_M2_S2 (m^2/s^2)."""
_ARM_S = 0.5
"""planner.sim.trigger.ARM_S."""
_WINDOW_S = 0.5
"""planner.sim.trigger.WINDOW_S."""
_IMPACT = 1
"""planner.risk.columns.IMPACT: the predicted-impact trigger's code."""
_MEASURED = (0, 1, 2, 3, 5, 6)
"""planner.risk.columns.MEASURED_ROWS: the rows of z a navigation estimate has."""
_HALF_PI = 0.5 * math.pi


def njit(function=None, *, entry: bool = False, refcounts: bool = True):
    """numba.njit with its machine code cached on disk (compiled once per machine and
    source; ``NUMBA_CACHE_DIR`` or the package's __pycache__ or ~/.cache/numba, the first
    writable); where none is writable numba refuses ``cache=True`` at import, and the
    kernel then compiles in memory at its first call instead of failing.

    The entry points release the GIL (a flight loop's thread, e.g. the executor's, keeps
    running through a 100 ms Monte Carlo). Helpers are inlined into them at numba's level
    (a call per column and step passing a dozen arrays costs as much as the step: twice
    the time measured);
    division by zero gives inf or nan as numpy's does (error_model "numpy"), not an
    exception, and a multiply-add may be one fused instruction (fastmath "contract" only,
    a quarter faster: one rounding fewer per fused pair, which the closed loop carries to
    a few 1e-10 relative in a 500-sample assessment's figures, 1e-15 unfused; no other
    fast-math licence, so nan and inf keep their meaning).

    ``refcounts`` False compiles without numba's reference counting (``_nrt``): an inlined
    helper's array arguments are new references in numba's IR, each an atomic increment
    and decrement per column and step that numba's pruning cannot remove across the
    helpers' branches; in :func:`fly_columns` those atomics were half its time (perf:
    NRT_incref/NRT_decref, bench/README.md issue 39). Such a function allocates no array
    (numba refuses to compile one that does), so it only reads and writes what its caller
    holds."""

    def wrap(f):
        options: dict = {"error_model": "numpy", "fastmath": {"contract"}}
        options.update({"nogil": True} if entry else {"inline": "always"})
        if not refcounts:
            options["_nrt"] = False
        try:
            return numba.njit(cache=True, **options)(f)
        except RuntimeError:
            return numba.njit(**options)(f)

    return wrap if function is None else wrap(function)


# fdlibm's __kernel_sin / __kernel_cos on [-pi/4, pi/4] and its pi/2 in two parts.
_S = (
    -1.66666666666666324348e-01,
    8.33333333332248946124e-03,
    -1.98412698298579493134e-04,
    2.75573137070700676789e-06,
    -2.50507602534068634195e-08,
    1.58969099521155010221e-10,
)
_C = (
    4.16666666666666019037e-02,
    -1.38888888888741095749e-03,
    2.48015872894767294178e-05,
    -2.75573143513906633035e-07,
    2.08757232129817482790e-09,
    -1.13596475577881948265e-11,
)
_PIO2_1, _PIO2_1T, _INVPIO2 = 1.57079632673412561417, 6.07710050650619224932e-11, 2 / math.pi


@njit
def sincos(x):
    """(sin x, cos x) within 2 ulp of libm's for |x| below ~1e5 (nan for nan and inf),
    written on floats alone so that a loop over columns vectorises: libm's sin and cos
    are calls, and numba's SVML (vector sin and cos) is not in the pip llvmlite
    (bench/README.md, issue 39). x - j pi/2 in two parts (Cody-Waite), then fdlibm's
    polynomials, the quadrant chosen by selects instead of an integer switch."""
    j = np.floor(x * _INVPIO2 + 0.5)  # a float (math.floor: an int, undefined at nan)
    r = (x - j * _PIO2_1) - j * _PIO2_1T
    z = r * r
    s = r + r * z * (_S[0] + z * (_S[1] + z * (_S[2] + z * (_S[3] + z * (_S[4] + z * _S[5])))))
    tail = _C[0] + z * (_C[1] + z * (_C[2] + z * (_C[3] + z * (_C[4] + z * _C[5]))))
    c = 1.0 - 0.5 * z + z * z * tail
    q = j - 4.0 * np.floor(0.25 * j)
    odd = q == 1.0 or q == 3.0
    sine, cosine = (c, s) if odd else (s, c)
    sine = -sine if q >= 2.0 else sine
    cosine = -cosine if q == 1.0 or q == 2.0 else cosine
    return sine, cosine


@njit
def _minimum(a: float, b: float) -> float:
    """np.minimum: nan if either is nan."""
    if math.isnan(a) or math.isnan(b):
        return math.nan
    return a if a < b else b


@njit
def _clip(a: float, lo: float, hi: float) -> float:
    return min(max(a, lo), hi)


@njit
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
    sine, cosine = sincos(theta)
    return (
        vx,
        (in_plane * sine - dx) * im,
        vz,
        (in_plane * cosine - dz) * im - _G,
        rate,
        vy,
        (fy - dy) * im,
        share * gain * (frame[2] * cmd[1] - fy),
    )


@njit
def decays(dt, tau):
    """The motors' lag's exp(-s / tau) at the RK4 stages' times s = 0, dt/2, dt (the same for
    every column of a step, so computed once a step)."""
    scale = max(tau, 1e-12)
    return math.exp(-0.0 / scale), math.exp(-(0.5 * dt) / scale), math.exp(-dt / scale)


@njit
def _thrust_at(start, target, decay, tau):
    """planner.model.airframe.thrust_response: the motors' lag, exact (``decay`` its
    exp(-elapsed / tau))."""
    if tau > 0.0:
        return target + (start - target) * decay
    return target


@njit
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


@njit
def rk4_step(z, dt, cmd, total, air, frame, im, flown, decay):
    """planner.sim.truth.step for one column: z (9-tuple) -> the next z (9-tuple);
    ``decay``: :func:`decays` of ``dt``."""
    target = frame[2] * total
    tau = flown[1]
    start = z[8] if tau > 0.0 else target
    f0 = _thrust_at(start, target, decay[0], tau)
    fh = _thrust_at(start, target, decay[1], tau)
    f1 = _thrust_at(start, target, decay[2], tau)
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


@njit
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


@njit
def aboard(t, release_time, payload, scale, gradual, xp, fp):
    """planner.sim.mass.ReleaseLaw.aboard for one column (``scale``: the time scale, floored)."""
    elapsed = t - release_time
    if not gradual:
        return payload if elapsed < 0.0 else 0.0
    return payload * _interp(elapsed / scale, xp, fp)


@njit
def inverse_mass(t0, dt, release_time, payload, vehicle, scale, gradual, xp, fp):
    """planner.sim.mass.ReleaseLaw.inverse_mass: the step's mean 1/m (1/kg)."""
    if not gradual:
        loaded = _clip((release_time - t0) / dt, 0.0, 1.0)
        return loaded / (vehicle + payload) + (1.0 - loaded) / vehicle
    return 1.0 / (vehicle + aboard(t0 + 0.5 * dt, release_time, payload, scale, gradual, xp, fp))


@njit
def landing(px, vx, pz, vz, py, vy, rise, side):
    """planner.sim.payload_flight.ideal_landing on the plane (G of eq. 12): (along, across)."""
    height = pz - rise * px - side * py
    closing = vz - rise * vx - side * vy
    disc = closing * closing + 2.0 * _G * height
    t = (closing + math.sqrt(max(disc, 0.0))) / _G
    return px + vx * t, py + vy * t


@njit
def tracked(k, m, pitch, nominal, nominal_u, gains, nominal_mass, lateral, limits):
    """planner.risk.simulate._tracked for one column: (theta_ref, total, f_y); ``m`` the
    estimate (6-tuple), ``limits`` (usable thrust, floor, k_p, k_d)."""
    e = (m[0] - nominal[k, 0], m[1] - nominal[k, 1], m[2] - nominal[k, 2])
    e = (e[0], e[1], e[2], m[3] - nominal[k, 3], pitch - nominal[k, 4])
    # The gain's rows summed in a loop (a list here would be a heap allocation per step).
    u0, u1 = 0.0, 0.0
    for j in range(5):
        u0 += gains[k, 0, j] * e[j]
        u1 += gains[k, 1, j] * e[j]
    u = (nominal_u[0, k] - u0, nominal_u[1, k] - u1)
    usable = limits[0]
    theta_ref = _clip(u[0], -_HALF_PI, _HALF_PI)
    in_plane = _clip(u[1], 0.0, usable)
    across = nominal_mass[k] * (limits[2] * m[4] + limits[3] * m[5])
    f_y = _clip(lateral[k] - across, -usable, usable)
    total = _clip(math.hypot(in_plane, f_y), min(limits[1], usable), usable)
    return theta_ref, total, f_y


@njit
def _catch(caught, c, release_time, t0, t1, before, after):
    """The payload's release state, interpolated at its release time within [t0, t1)."""
    if math.isnan(caught[0, c]) and release_time < t1:
        a = min(max((release_time - t0) / (t1 - t0), 0.0), 1.0)
        for i in range(6):
            r = _MEASURED[i]
            caught[i, c] = before[r] + a * (after[r] - before[r])


@njit
def _fire(k, c, m, times, scal, trigger, book, caught, rt, zp, z, delay):
    """The predicted-impact trigger of column ``c`` at step ``k`` (Run.trigger): its new
    release time."""
    t = times[k]
    if trigger[c] != _IMPACT or not math.isinf(rt) or t < scal[2] - _ARM_S:
        return rt
    aim = scal[3]
    now = landing(m[0], m[1], m[2], m[3], m[4], m[5], scal[0], scal[1])[0]
    before = book[5, c]
    tp = times[max(k - 1, 0)]
    crossed = math.nan
    if math.isfinite(before) and before < aim and now >= aim:
        crossed = tp + (aim - before) / (now - before) * (t - tp)
    late = t >= scal[2] + _WINDOW_S
    if math.isfinite(crossed) or late or now >= aim:
        rt = (crossed if math.isfinite(crossed) else t) + delay
    book[5, c] = now
    if k > 0:
        _catch(caught, c, rt, times[k - 1], t, zp, z)
    return rt


@njit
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


@njit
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


@njit(entry=True, refcounts=False)
def fly_columns(k0, k1, times, dt, grid_u, scal, flown, sample, trigger, col, gusts, noise, track,
         tracking, gradual, xp, fp, zs, caught, book, clear_out, path_out, record,
         work):  # fmt: skip
    """Fly every column over steps k0..k1-1 in place (zs: z and z_prev, (2, 9, C); book:
    min clearance, aboard, parcels (3), prediction, release time; (7, C); work (16, C):
    scratch).

    Steps outside, columns inside, as the numpy loop: each step reads its gusts, noise
    and states as contiguous rows across the columns (a column's whole flight at a time
    strides through them and spends most of its time waiting on memory). A step is three
    passes over the columns: the command, trigger and 1/m of each (branches, lookups),
    then the RK4 step of all (:func:`_rk4_columns`: no branch, no call, so it vectorises),
    then the catch, parcels and clearance of each."""
    for k in range(k0, k1):
        decay = decays(dt[k], flown[1])
        for c in range(sample.size):
            _prepare(k, c, times, dt, grid_u, scal, flown, sample, trigger, col, gusts, noise,
                     track, tracking, gradual, xp, fp, zs, caught, book, work)  # fmt: skip
        _rk4_columns(zs, work, col, dt[k], flown, decay)
        for c in range(sample.size):
            _finish(k, k0, c, times, scal, col, gradual, xp, fp, zs, caught, book, clear_out,
                    path_out, record, work)  # fmt: skip


@njit
def _prepare(k, c, times, dt, grid_u, scal, flown, sample, trigger, col, gusts, noise, track,
             tracking, gradual, xp, fp, zs, caught, book, work):  # fmt: skip
    """Column ``c``'s air, command, trigger and mean 1/m at step ``k``, into work rows 9-15."""
    z = (zs[0, 0, c], zs[0, 1, c], zs[0, 2, c], zs[0, 3, c], zs[0, 4, c], zs[0, 5, c],
         zs[0, 6, c], zs[0, 7, c], zs[0, 8, c])  # fmt: skip
    s = sample[c]
    t0, h = times[k], dt[k]
    u, m = _command(k, c, s, z, col, grid_u, noise, track, scal, tracking)
    rt = book[6, c]
    if tracking:
        zp = (zs[1, 0, c], zs[1, 1, c], zs[1, 2, c], zs[1, 3, c], zs[1, 4, c], zs[1, 5, c],
              zs[1, 6, c], zs[1, 7, c], zs[1, 8, c])  # fmt: skip
        rt = _fire(k, c, m, times, scal, trigger, book, caught, rt, zp, z, col[8, c])
        book[6, c] = rt
    for i in range(3):
        work[9 + i, c] = col[i, c] + gusts[k, i, s]
    work[12, c], work[13, c], work[14, c] = u[0], u[1], u[2]
    work[15, c] = inverse_mass(t0, h, rt, col[7, c], col[6, c], col[9, c], gradual, xp, fp)


@njit
def _rk4_columns(zs, work, col, h, flown, decay):
    """Every column's RK4 step from zs[0] into work rows 0-8 (reading rows 9-15)."""
    for c in range(zs.shape[2]):
        z = (zs[0, 0, c], zs[0, 1, c], zs[0, 2, c], zs[0, 3, c], zs[0, 4, c], zs[0, 5, c],
             zs[0, 6, c], zs[0, 7, c], zs[0, 8, c])  # fmt: skip
        air = (work[9, c], work[10, c], work[11, c])
        frame = (col[3, c], col[4, c], col[5, c])
        zn = rk4_step(z, h, (work[12, c], work[14, c]), work[13, c], air, frame, work[15, c],
                      flown, decay)  # fmt: skip
        work[0, c], work[1, c], work[2, c] = zn[0], zn[1], zn[2]
        work[3, c], work[4, c], work[5, c] = zn[3], zn[4], zn[5]
        work[6, c], work[7, c], work[8, c] = zn[6], zn[7], zn[8]


@njit
def _finish(k, k0, c, times, scal, col, gradual, xp, fp, zs, caught, book, clear_out, path_out,
            record, work):  # fmt: skip
    """Column ``c`` after step ``k``: the catch, the parcels, the clearance, z moved on."""
    z = (zs[0, 0, c], zs[0, 1, c], zs[0, 2, c], zs[0, 3, c], zs[0, 4, c], zs[0, 5, c],
         zs[0, 6, c], zs[0, 7, c], zs[0, 8, c])  # fmt: skip
    zn = (work[0, c], work[1, c], work[2, c], work[3, c], work[4, c], work[5, c],
          work[6, c], work[7, c], work[8, c])  # fmt: skip
    rt = book[6, c]
    _catch(caught, c, rt, times[k], times[k + 1], z, zn)
    if gradual:
        _parcel(c, times[k + 1], rt, col, book, gradual, xp, fp, z, zn, scal)
    clearance = zn[2] - scal[0] * zn[0] - scal[1] * zn[5]
    clear_out[k - k0, c] = clearance
    least = book[0, c]
    if math.isnan(least) or math.isnan(clearance):
        book[0, c] = math.nan
    elif clearance < least:
        book[0, c] = clearance
    for r in range(9):
        zs[1, r, c], zs[0, r, c] = z[r], zn[r]
        if record:
            path_out[k - k0, r, c] = zn[r]


@njit
def _safe(z, rise, side, thrust, mass):
    """planner.risk.recovery.safe for one column."""
    rate = z[3] - rise * z[1] - side * z[6]
    return z[3] >= 0.0 and rate >= 0.0 and thrust * math.cos(z[4]) >= mass * _G


@njit
def _gust(knots, gusts, t, s):
    """planner.risk.columns.Columns.air's gusts of sample ``s`` at time ``t`` (3-tuple)."""
    j = min(max(np.searchsorted(knots, t, side="right") - 1, 0), len(knots) - 2)
    share = min(max((t - knots[j]) / (knots[j + 1] - knots[j]), 0.0), 1.0)
    return (
        gusts[0, j, s] + share * (gusts[0, j + 1, s] - gusts[0, j, s]),
        gusts[1, j, s] + share * (gusts[1, j + 1, s] - gusts[1, j, s]),
        gusts[2, j, s] + share * (gusts[2, j + 1, s] - gusts[2, j, s]),
    )


@njit(entry=True, refcounts=False)
def level_off_columns(z, mass, least, scal, flown, sample, col, knots, gusts, tail_t, out,
                      touched):  # fmt: skip
    """planner.risk.recovery.level_off for every column, in place: ``least`` (C,) the least
    clearance, ``out`` (T, C) the clearance at each tail step (held once a column is safe
    or has touched), ``touched`` (C,) whether it touched the terrain; ``scal`` (rise, side,
    levelling thrust, f_y, step); ``tail_t`` (T,) the steps' start times. Returns the tail
    steps any column flew."""
    rise, side, thrust, f_y, h = scal[0], scal[1], scal[2], scal[3], scal[4]
    decay = decays(h, flown[1])
    for c in range(sample.size):
        touched[c] = least[c] < 0.0
    used = 0
    for c in range(sample.size):
        zc = (z[0, c], z[1, c], z[2, c], z[3, c], z[4, c], z[5, c], z[6, c], z[7, c], z[8, c])
        clearance = zc[2] - rise * zc[0] - side * zc[5]
        active = not touched[c] and not _safe(zc, rise, side, thrust, mass[c])
        frame = (col[3, c], col[4, c], col[5, c])
        for i in range(tail_t.size):
            if active:
                g = _gust(knots, gusts, tail_t[i], sample[c])
                air = (col[0, c] + g[0], col[1, c] + g[1], col[2, c] + g[2])
                zc = rk4_step(zc, h, (0.0, f_y), thrust, air, frame, 1.0 / mass[c], flown, decay)
                clearance = zc[2] - rise * zc[0] - side * zc[5]
                if math.isnan(least[c]) or math.isnan(clearance):
                    least[c] = math.nan
                elif clearance < least[c]:
                    least[c] = clearance
                hit = clearance < 0.0
                touched[c] = touched[c] or hit
                used = max(used, i + 1)
                active = not hit and not _safe(zc, rise, side, thrust, mass[c])
            out[i, c] = clearance
    return used
