"""Initial guesses for the drop OCP, from the envelope figures alone.

The guess follows the shape of the paper's Fig. 3: a dive at high pitch and
full thrust to a release point from which a payload falls onto the target,
then a pull-out past the target. It need not be feasible; it must be close
enough for IPOPT to find the basin of the dive, and every node of it lies
above the terrain.
"""

from __future__ import annotations

import math

import numpy as np

from planner.compiled.solvers import CompiledProblem
from planner.model.ballistics import fall_time_to_level
from planner.model.constants import GRAVITY_MPS2
from planner.model.dynamics import rk4_step, state_derivative
from planner.model.environment import in_plane, in_plane_thrust_limit
from planner.ocp.parameters import OcpParameters

GUESS_GROUND_MARGIN_M = 0.5
"""m: a guess's node over a DEM is at least this far above h_min over its profile."""


def envelope_guess(
    problem: CompiledProblem, values: OcpParameters[float], heading: tuple[float, float]
) -> np.ndarray:
    """A dive-release-recover guess for ``problem`` with parameters ``values``.

    ``heading`` is x_T = (east, north) of the run (the window's middle when
    the heading is free).
    """
    shape = problem.shape
    m_loaded = values.m_uav + values.m_pyld
    thrust = values.f_usable
    rise = values.grad_e * heading[0] + values.grad_n * heading[1]
    h_min = values.h_min
    px0, vx0, pz0 = values.px0, values.vx0, values.pz0
    x_rel, z_rel, vx_rel, vz_rel, t_ff = _release_point(values, heading)

    tau_app = max(2.0 * (x_rel - px0) / max(vx0 + vx_rel, 1.0), 0.5)
    unloaded_excess = max(thrust / (values.m_uav * GRAVITY_MPS2) - 1.0, 0.05)
    tau_rec = max(1.0, 1.5 * abs(vz_rel) / (unloaded_excess * GRAVITY_MPS2))
    tau_rel = shape.release_class.guess_duration_s(values)  # the pump's is fixed (eq. 9)
    taus = {"approach": tau_app, "release": tau_rel, "recovery": tau_rec}

    theta_dive = min(1.25, math.acos(min(m_loaded * GRAVITY_MPS2 / thrust, 1.0)) + 0.4)
    X, U = [], []
    # Approach: position blends smoothly, speed ramps to the release state.
    for j in range(shape.approach + 1):
        s = j / shape.approach
        X.append(
            [
                px0
                + (x_rel - px0)
                * (s * s * (1.0 - vx0 / max(vx_rel, 1e-6)) + s * vx0 / max(vx_rel, 1e-6)),
                vx0 + (vx_rel - vx0) * s,
                pz0 + (z_rel - pz0) * s * s,
                vz_rel * s,
                theta_dive * min(3.0 * s, 1.0),
            ]
        )
    for _ in range(shape.approach):
        U.append([theta_dive, 1.0])
    # Release: carry on along the release velocity.
    x, z = x_rel, z_rel
    dt_rel = taus["release"] / max(shape.release, 1)
    for _ in range(shape.release):
        x += vx_rel * dt_rel
        z = max(z + vz_rel * dt_rel, x * rise + h_min + 0.5)
        X.append([x, vx_rel, z, vz_rel, theta_dive * 0.5])
        U.append([0.0, 1.0])
    # Recovery: brake the fall and climb out past the target.
    x_end = max(x + 0.5 * vx_rel * tau_rec, 1.0)
    for j in range(1, shape.recovery + 1):
        s = j / shape.recovery
        xj = x + (x_end - x) * s
        vz = vz_rel + (0.5 - vz_rel) * s
        zj = max(z + 0.5 * (vz_rel + vz) * tau_rec * s, xj * rise + h_min + 1.0)
        X.append([xj, vx_rel * (1.0 - 0.8 * s), zj, vz, -0.3])
        U.append([-0.3, 1.0])

    states = np.array(X)
    if values.terrain is not None:
        # Over a DEM the dive keeps above its profile as it keeps above the plane.
        ground = np.asarray(values.terrain.height_m(states[:, 0]), dtype=float)
        states[:, 2] = np.maximum(states[:, 2], ground + h_min + GUESS_GROUND_MARGIN_M)
    parts = {
        "X": states,
        "U": np.array(U),
        "tau": np.array([taus[name] for name, _ in shape.stages]),
        "t_ff": np.array([t_ff]),
    }
    parts.update(shape.release_class.guess_variables(values, shape.release))
    if shape.failsafe:
        parts.update(level_off(values, heading, X[shape.release_node], shape.failsafe_intervals))
    if shape.heading_free:
        parts["heading"] = np.array(heading)
    return problem.layout.pack(parts)


def _release_point(
    values: OcpParameters[float], heading: tuple[float, float]
) -> tuple[float, float, float, float, float]:
    """(p_x, p_z, v_x, v_z, t_ff) of the guess's release: fast (a good share of v_max in
    the air), descending, and high enough above the terrain; the fall time follows from G."""
    thrust, k = values.f_usable, values.k_drag
    wind_along = values.wind_e * heading[0] + values.wind_n * heading[1]
    rise = values.grad_e * heading[0] + values.grad_n * heading[1]
    h_min = values.h_min
    px0, pz0 = values.px0, values.pz0
    v_max = math.sqrt(thrust / k)
    vx_rel = max(0.7 * v_max + wind_along, 2.0)
    vz_rel = -0.15 * v_max
    height_floor = h_min + 2.0
    t_ff = 0.4
    for _ in range(60):
        x_rel = -vx_rel * t_ff
        z_rel = -vz_rel * t_ff + 0.5 * GRAVITY_MPS2 * t_ff**2
        if z_rel - x_rel * rise >= height_floor and x_rel > px0 * 0.6:
            break
        t_ff *= 1.1
    if x_rel <= px0 * 0.6:
        # A short run-in: release closer, slower.
        x_rel = 0.5 * px0
        vx_rel = max(-x_rel / t_ff, 1.0)
        z_rel = max(pz0 * 0.6, height_floor + x_rel * rise)
        vz_rel = (0.5 * GRAVITY_MPS2 * t_ff**2 - z_rel) / t_ff
    t_ff = fall_time_to_level(z_rel, vz_rel)
    return x_rel, z_rel, vx_rel, vz_rel, t_ff


def level_off(
    values: OcpParameters[float], heading: tuple[float, float], release_state, intervals: int
) -> dict[str, np.ndarray]:
    """The stuck-payload branch's guess (XF, UF, tau_F): from the release state the loaded
    vehicle levels off at full thrust (theta_ref = 0) over ``intervals`` intervals, flown
    by eq. 13 and RK4 (eq. 16); nodes below the clearance are lifted onto it."""
    m_loaded = values.m_uav + values.m_pyld
    k, k_theta = values.k_drag, values.k_theta
    plane = in_plane((values.wind_e, values.wind_n), (values.grad_e, values.grad_n), heading)
    thrust = float(in_plane_thrust_limit(values.f_usable, k, plane.wind_across))
    excess = max(thrust / (m_loaded * GRAVITY_MPS2) - 1.0, 0.02)
    tau = max(1.0, 1.5 * max(-release_state[3], 0.0) / (excess * GRAVITY_MPS2))
    tau = min(tau, 0.9 * intervals)  # inside the bound of 1 s per step
    dt = tau / intervals

    def derivative(z):
        return state_derivative(
            z, 0.0, thrust, m_loaded, k, k_theta, plane.wind_along, plane.wind_vertical, ops=np
        )

    x = [float(v) for v in release_state]
    nodes = []
    for _ in range(intervals):
        x = [float(v) for v in rk4_step(derivative, x, dt)]
        nodes.append(x)
    XF = np.array(nodes)
    floor = XF[:, 0] * float(plane.rise) + values.h_min + 0.5
    XF[:, 2] = np.maximum(XF[:, 2], floor)
    XF[-1, 3] = max(XF[-1, 3], 0.0)
    UF = np.column_stack([np.zeros(intervals), np.ones(intervals)])
    return {"XF": XF, "UF": UF, "tau_F": np.array([tau])}
