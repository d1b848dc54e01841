"""A plan's controls flown again by SciPy's ``solve_ivp`` at 1 ms on the paper's equations
(eq. 2's drag, eq. 6's pitch loop, the mass step of eq. 8): an integrator of the tests' own,
not the verifier's."""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from planner.model.constants import GRAVITY_MPS2


def reflown(plan: dict, request: dict) -> tuple[np.ndarray, np.ndarray]:
    """(times, states) of the plan's controls flown by solve_ivp at 1 ms (eqs. 2, 6, 8)."""
    vehicle = request["vehicle"]
    k, k_theta = vehicle["drag_k_kg_per_m"], vehicle["pitch_gain_per_s"]
    m_uav, m_p = vehicle["mass_kg"], request["payload"]["mass_kg"]
    t_rel = plan["release"]["time_s"]
    w = np.array(plan["solution"]["w"])
    n = plan["solution"]["approach"] + plan["solution"]["release"] + plan["solution"]["recovery"]
    X = w[: 5 * (n + 1)].reshape(n + 1, 5)
    U = w[5 * (n + 1) : 5 * (n + 1) + 2 * n].reshape(n, 2)
    stage_ends = [s["end_s"] for s in plan["stages"]]
    counts = [s["intervals"] for s in plan["stages"]]
    starts = [0.0] + stage_ends[:-1]
    node_times = np.concatenate(
        [
            np.linspace(t0, t1, c + 1)[:-1]
            for t0, t1, c in zip(starts, stage_ends, counts, strict=True)
        ]
        + [[stage_ends[-1]]]
    )
    thrust_max = vehicle["max_thrust_n"] * vehicle["usable_thrust_fraction"]

    def rhs(t, x, theta_ref, thrust, mass):
        _, vx, _, vz, theta = x
        speed = math.sqrt(vx * vx + vz * vz + 1e-4)
        ax = (thrust * math.sin(theta) - k * speed * vx) / mass
        az = (thrust * math.cos(theta) - k * speed * vz) / mass - GRAVITY_MPS2
        return [vx, ax, vz, az, k_theta * (theta_ref - theta)]

    x = X[0].copy()
    times, states = [np.zeros(1)], [x[None, :]]
    for j in range(n):
        t0, t1 = node_times[j], node_times[j + 1]
        mass = m_uav + (m_p if t0 < t_rel - 1e-9 else 0.0)
        grid = np.arange(t0, t1, 1e-3)[1:]
        out = solve_ivp(
            rhs,
            (t0, t1),
            x,
            args=(U[j, 0], U[j, 1] * thrust_max, mass),
            t_eval=np.append(grid, t1),
            rtol=1e-9,
            atol=1e-9,
            max_step=1e-3,
        )
        x = out.y[:, -1]
        times.append(out.t)
        states.append(out.y.T)
    return np.concatenate(times), np.vstack(states)
