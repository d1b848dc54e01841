"""The plan between its nodes, and sampled at a fixed dt in ENU for trackers.

Each interval is integrated from its node with the interval's control in
:data:`SUBSTEPS` RK4 substeps (compiled, :mod:`planner.report.dense_kernel`, where it
covers the plan; else all intervals at once in numpy), and the
samples are cubic Hermite interpolants of that dense solution: positions,
velocities and pitch then satisfy eqs. 6 and 13 to well under 0.1 %, which
a tracker differentiating the setpoints relies on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.model.dynamics import drag_forces, is_per_axis, plane_air, state_derivative
from planner.model.release.bucket import BucketRelease
from planner.model.release.immediate import ImmediateRelease
from planner.model.release.pump import PumpRelease
from planner.report import dense_kernel
from planner.report.manoeuvre import Manoeuvre

DEFAULT_DT_S = 0.02
SUBSTEPS = 16


@dataclass(frozen=True)
class Dense:
    """States at SUBSTEPS + 1 points per interval: times (N, S+1), states (N, S+1, 5),
    derivatives (N, S+1, 5), mass (N, S+1)."""

    plan: Manoeuvre
    times: np.ndarray
    states: np.ndarray
    derivatives: np.ndarray
    mass: np.ndarray

    def at(self, t) -> tuple[np.ndarray, np.ndarray]:
        """States (n, 5) and masses (n,) at times ``t`` (cubic Hermite between substeps)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        node_times = self.plan.node_times
        k = np.clip(np.searchsorted(node_times, t, side="right") - 1, 0, len(node_times) - 2)
        h = (node_times[k + 1] - node_times[k]) / SUBSTEPS
        local = np.clip(t - node_times[k], 0.0, h * SUBSTEPS)
        j = np.minimum((local / h).astype(int), SUBSTEPS - 1)
        s = ((local - j * h) / h)[:, None]
        x0, x1 = self.states[k, j], self.states[k, j + 1]
        d0, d1 = self.derivatives[k, j] * h[:, None], self.derivatives[k, j + 1] * h[:, None]
        h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
        h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
        states = h00 * x0 + h10 * d0 + h01 * x1 + h11 * d1
        mass = self.mass[k, j] + s[:, 0] * (self.mass[k, j + 1] - self.mass[k, j])
        return states, mass


def kernel_rate(plan: Manoeuvre) -> float | None:
    """da/dt in the release stage when the compiled kernel covers ``plan``
    (:mod:`planner.report.dense_kernel`: a uniform wind and a release model whose mass
    variable is the mass at a constant rate, immediate 0 and pump -Q of eq. 8, or the
    bucket, nan: its s of eq. 11), else None (a wind profile, another release model)."""
    release = plan.scenario.payload.release
    if plan.profiled or plan.drag_vector not in (0.0, 1.0):
        return None
    if type(release) is ImmediateRelease:
        return 0.0
    if type(release) is PumpRelease:
        return -release.flow_kg_per_s
    if type(release) is BucketRelease:
        return math.nan
    return None


def dense(plan: Manoeuvre) -> Dense:
    """Integrate every interval from its node in SUBSTEPS RK4 steps: compiled where
    :func:`kernel_rate` says the kernel covers the plan (the same numbers as
    :func:`dense_reference`), else the numpy reference (a wind profile)."""
    rate = kernel_rate(plan)
    if rate is None:
        return dense_reference(plan)
    v, release = plan.scenario.vehicle, plan.scenario.payload.release
    in_release = np.array([name == "release" for name in plan.stage_names], dtype=bool)
    a0 = plan.interval_mass.copy()  # as dense_reference's
    a0[in_release] = release.dense_start(a0[in_release], plan.release_variables)
    h = np.diff(plan.node_times) / SUBSTEPS
    uniform = plan.plane.wind_along, plan.plane.wind_across, plan.plane.wind_vertical
    params = (v.drag_k_kg_per_m, v.pitch_gain_per_s, *uniform, plan.drag_vector)
    limits = (plan.thrust_limit, plan.usable_thrust)
    # eq. 11's hole, bucket and fluid (read only for the bucket's nan rate).
    tank = (0.0, 1.0, 0.0)
    if isinstance(release, BucketRelease):
        tank = (release.hole_area_m2, release.base_area_m2, release.fluid_density_kg_per_m3)
    states, derivatives, aug = dense_kernel.run(
        plan.states[:-1],
        a0,
        h,
        plan.controls[:, 0],
        plan.controls[:, 1],
        np.where(in_release, rate, 0.0),
        (*params, *limits, v.mass_kg, *tank),
        SUBSTEPS,
    )
    mass = aug.copy()
    mass[in_release] = release.dense_mass(v.mass_kg, aug[in_release])
    times = plan.node_times[:-1, None] + h[:, None] * np.arange(SUBSTEPS + 1)[None, :]
    return Dense(plan, times, states, derivatives, mass)


def dense_reference(plan: Manoeuvre) -> Dense:
    """Integrate every interval from its node (all at once, numpy) in SUBSTEPS RK4 steps:
    any release model, a wind profile (the air at each state's height)."""
    scenario = plan.scenario
    v = scenario.vehicle
    release = scenario.payload.release
    n = plan.intervals
    theta_ref, share = plan.controls[:, 0], plan.controls[:, 1]
    uniform = plan.plane.wind_along, plan.plane.wind_across, plan.plane.wind_vertical
    vector = plan.drag_vector
    in_release = np.array([name == "release" for name in plan.stage_names], dtype=bool)

    # Augmented state a: the mass, except in the release stage, where it is the release
    # model's mass variable (the bucket's s = sqrt(payload), as in the compiled problem).
    a0 = plan.interval_mass.copy()
    a0[in_release] = release.dense_start(a0[in_release], plan.release_variables)

    def mass_of(a):
        m = a.copy()
        m[in_release] = release.dense_mass(v.mass_kg, a[in_release])
        return m

    def rhs(x, a):
        m = mass_of(a)
        if plan.profiled:  # the wind at each state's height
            air = plan.air_at(x[:, 0], x[:, 2])
            wa, wc, wv = air.wind_along, air.wind_across, air.wind_vertical
        else:
            wa, wc, wv = uniform
        k = v.drag_k_kg_per_m
        # The drag of eq. 2 (or 13) once for the crosswind's share (eq. 7) and the release
        # stage's vertical drag: each was its own call, half of this function's time.
        forces = drag_forces(k, plane_air(x[:, 1], x[:, 3], wa, wc, wv), vector, np)
        crosswind = None if is_per_axis(vector) else np.abs(forces[1])
        # With eq. 2 the crosswind drag, and so the in-plane limit, follows the airspeed.
        thrust = share * plan.in_plane_limit(x, crosswind)
        dx = state_derivative(
            list(x.T), theta_ref, thrust, m, k, v.pitch_gain_per_s, wa, wv, np, wc, vector
        )
        da = np.zeros(n)
        da[in_release] = release.dense_rate(
            x[in_release], thrust[in_release], m[in_release], forces[2][in_release]
        )
        return np.column_stack(dx), da

    h = np.diff(plan.node_times) / SUBSTEPS
    x, a = plan.states[:-1].copy(), a0
    states, derivs, aug = [x], [], [a]
    for _ in range(SUBSTEPS):
        k1, q1 = rhs(x, a)
        derivs.append(k1)
        k2, q2 = rhs(x + 0.5 * h[:, None] * k1, a + 0.5 * h * q1)
        k3, q3 = rhs(x + 0.5 * h[:, None] * k2, a + 0.5 * h * q2)
        k4, q4 = rhs(x + h[:, None] * k3, a + h * q3)
        x = x + h[:, None] / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        a = a + h / 6.0 * (q1 + 2 * q2 + 2 * q3 + q4)
        states.append(x)
        aug.append(a)
    derivs.append(rhs(x, a)[0])
    times = plan.node_times[:-1, None] + h[:, None] * np.arange(SUBSTEPS + 1)[None, :]
    return Dense(
        plan=plan,
        times=times,
        states=np.stack(states, axis=1),
        derivatives=np.stack(derivs, axis=1),
        mass=np.stack([mass_of(ai) for ai in aug], axis=1),
    )


def sample(plan: Manoeuvre, dt_s: float = DEFAULT_DT_S) -> list[dict]:
    """Samples ``{t_s, stage, position_m, velocity_mps, pitch_rad, pitch_ref_rad,
    thrust_n, mass_kg}`` from 0 to t_f at ``dt_s`` (the last one at t_f), every number a
    finite plain float (ValueError otherwise, as :func:`planner.report.result.finite`)."""
    t_f = plan.final_time
    times = np.arange(0.0, t_f + 1e-9, dt_s)
    if t_f - times[-1] > 1e-9:
        times = np.append(times, t_f)
    states, mass = dense(plan).at(times)
    k = np.clip(np.searchsorted(plan.node_times, times, side="right") - 1, 0, plan.intervals - 1)
    e, n = plan.heading_xy
    # The total thrust of eq. 7 at each sample: sqrt((u c)^2 + D^2), c and D at its state.
    in_plane = plan.controls[k, 1] * plan.in_plane_limit(states)
    thrust = np.hypot(in_plane, plan.crosswind_drag_n(states))
    columns = (times, k, states, thrust, mass)
    # Checked here as arrays, so a caller need not walk the samples (finite(), ~1 ms).
    if not all(np.isfinite(column).all() for column in (*columns, plan.controls[:, 0])):
        raise ValueError("non-finite number in the plan's sampled trajectory")
    # Plain floats by tolist (the same numbers as float() of each, a tenth of the time).
    names, refs = plan.stage_names, plan.controls[:, 0].tolist()
    rows = zip(*(column.tolist() for column in columns), strict=True)
    return [
        {
            "t_s": t,
            "stage": names[kk],
            "position_m": [px * e, px * n, pz],
            "velocity_mps": [vx * e, vx * n, vz],
            "pitch_rad": theta,
            "pitch_ref_rad": refs[kk],
            "thrust_n": f,
            "mass_kg": m,
        }
        for t, kk, (px, vx, pz, vz, theta), f, m in rows
    ]


def peak_horizontal_speed(plan: Manoeuvre, samples: list[dict]) -> float:
    speeds = [math.hypot(s["velocity_mps"][0], s["velocity_mps"][1]) for s in samples]
    return float(max(max(speeds), np.abs(plan.states[:, 1]).max()))
