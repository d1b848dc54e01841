"""The naive baseline: the paper's OCP as a competent reader would first write it.

CasADi Opti with MX expressions, the problem built anew for every request,
multiple shooting with RK4 and free step lengths, the heading free from a
fixed initial guess (x_T = (0, 1), north), a straight-line initial guess,
IPOPT with its defaults. The bucket's eq. 11 is written as printed, in the
mass. Same model as :mod:`planner` (eqs. 6-18), none of its tricks.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import casadi as ca

G = 9.80665


@dataclass
class NaiveResult:
    success: bool
    cost: float
    heading_deg: float
    wall_s: float
    status: str


def solve_naive(request: dict) -> NaiveResult:
    """Build and solve one request (``schemas.PlanRequest`` dumped) the naive way."""
    started = time.perf_counter()
    v = request["vehicle"]
    payload = request["payload"]
    release = payload["release"]
    env = request["environment"]
    start = request["start"]
    con = request["constraints"]
    w = request["weights"]
    nodes = request["nodes"]
    model = release["model"]
    n_app, n_rec = nodes["approach"], nodes["recovery"]
    n_rel = 0 if model == "immediate" else nodes["release"]
    n = n_app + n_rel + n_rec

    m_uav, m_p = v["mass_kg"], payload["mass_kg"]
    f_max = v["max_thrust_n"] * v["usable_thrust_fraction"]
    k, k_theta = v["drag_k_kg_per_m"], v["pitch_gain_per_s"]
    b = math.radians(env["wind"]["from_bearing_deg"])
    wind = (-env["wind"]["speed_mps"] * math.sin(b), -env["wind"]["speed_mps"] * math.cos(b))
    u = math.radians(env["terrain"]["uphill_bearing_deg"])
    grade = env["terrain"]["grade_percent"] / 100.0
    r = (grade * math.sin(u), grade * math.cos(u))

    opti = ca.Opti()
    X = opti.variable(5, n + 1)
    U = opti.variable(2, n)
    dt = opti.variable(3)
    t_ff = opti.variable()
    x_t = opti.variable(2)
    mass = opti.variable(n + 1) if model != "immediate" else None

    w_par = wind[0] * x_t[0] + wind[1] * x_t[1]
    w_perp = -wind[0] * x_t[1] + wind[1] * x_t[0]
    w_up = r[0] * wind[0] + r[1] * wind[1]
    rise = r[0] * x_t[0] + r[1] * x_t[1]

    def f(x, ctrl, m):
        c_th = ca.sqrt(1 - (k * w_perp**2 / ctrl[1]) ** 2)  # eq. 7
        ax = (ctrl[1] * c_th * ca.sin(x[4]) - k * (x[1] - w_par) * ca.fabs(x[1] - w_par)) / m
        az = (ctrl[1] * c_th * ca.cos(x[4]) - k * (x[3] - w_up) * ca.fabs(x[3] - w_up)) / m - G
        return ca.vertcat(x[1], ax, x[3], az, k_theta * (ctrl[0] - x[4]))

    def mdot(x, ctrl, m):
        if model == "pump":
            return -release["flow_kg_per_s"]
        c_th = ca.sqrt(1 - (k * w_perp**2 / ctrl[1]) ** 2)
        g_f = (ctrl[1] * c_th * ca.cos(x[4]) - k * (x[3] - w_up) * ca.fabs(x[3] - w_up)) / m
        return -release["hole_area_m2"] * ca.sqrt(
            2 * g_f * release["fluid_density_kg_per_m3"] * (m - m_uav) / release["base_area_m2"]
        )

    for i in range(n):
        stage = 0 if i < n_app else (1 if i < n_app + n_rel else 2)
        h = dt[stage]
        xi, ui = X[:, i], U[:, i]
        if stage == 1:
            z = ca.vertcat(xi, mass[i])

            def fz(z, ui=ui):
                return ca.vertcat(f(z[:5], ui, z[5]), mdot(z[:5], ui, z[5]))

            k1 = fz(z)
            k2 = fz(z + h / 2 * k1)
            k3 = fz(z + h / 2 * k2)
            k4 = fz(z + h * k3)
            zn = z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            opti.subject_to(X[:, i + 1] == zn[:5])
            opti.subject_to(mass[i + 1] == zn[5])
        else:
            m = m_uav + m_p if stage == 0 else m_uav
            k1 = f(xi, ui, m)
            k2 = f(xi + h / 2 * k1, ui, m)
            k3 = f(xi + h / 2 * k2, ui, m)
            k4 = f(xi + h * k3, ui, m)
            opti.subject_to(X[:, i + 1] == xi + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4))
    if mass is not None:
        opti.subject_to(mass[n_app] == m_uav + m_p)
        opti.subject_to(mass[n_app + n_rel] == m_uav)
        opti.subject_to(opti.bounded(m_uav, mass[n_app : n_app + n_rel + 1], m_uav + m_p))
        if model == "pump":
            opti.subject_to(dt[1] * n_rel * release["flow_kg_per_s"] == m_p)

    rel = X[:, n_app]
    opti.subject_to(rel[0] + rel[1] * t_ff == 0)  # G
    opti.subject_to(rel[2] + rel[3] * t_ff - G / 2 * t_ff**2 == 0)
    opti.subject_to(t_ff >= 0)
    opti.subject_to(X[2, :] - X[0, :] * rise >= con["min_clearance_m"])  # H, eq. 18
    opti.subject_to(ca.sumsqr(x_t) == 1)
    opti.subject_to(opti.bounded(-math.pi / 2, X[4, :], math.pi / 2))
    opti.subject_to(opti.bounded(-math.pi / 2, U[0, :], math.pi / 2))
    opti.subject_to(opti.bounded(1e-3, U[1, :], f_max))
    opti.subject_to(dt >= 1e-3)
    opti.subject_to(dt <= 1.0)
    opti.subject_to(
        X[:, 0] == ca.vertcat(-start["distance_m"], start["speed_mps"], start["altitude_m"], 0, 0)
    )
    opti.subject_to(X[0, n] >= 0)
    opti.subject_to(X[1, n] >= 0)
    opti.subject_to(X[3, n] >= 0)
    if con.get("heading_deg") is not None:
        psi = math.radians(con["heading_deg"])
        opti.subject_to(x_t == ca.vertcat(math.sin(psi), math.cos(psi)))

    t_f = n_app * dt[0] + n_rel * dt[1] + n_rec * dt[2]
    opti.minimize(w["time"] * t_f + w["release_altitude"] * rel[2] - w["release_speed"] * rel[1])

    # Straight line from the start to 20 m past the target, hovering thrust.
    for i in range(n + 1):
        s = i / n
        opti.set_initial(
            X[:, i], [-start["distance_m"] * (1 - s) + 20 * s, 5.0, start["altitude_m"], 0.0, 0.3]
        )
    opti.set_initial(U[0, :], 0.3)
    opti.set_initial(U[1, :], 0.9 * f_max)
    opti.set_initial(dt, 0.1)
    opti.set_initial(t_ff, 1.0)
    opti.set_initial(x_t, [0.0, 1.0])
    if mass is not None:
        opti.set_initial(mass, m_uav + m_p / 2)
    opti.solver(
        "ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes", "max_wall_time": 30.0}
    )
    try:
        sol = opti.solve()
        stats = sol.stats()
        xt = sol.value(x_t)
        return NaiveResult(
            True,
            float(sol.value(opti.f)),
            math.degrees(math.atan2(xt[0], xt[1])) % 360.0,
            time.perf_counter() - started,
            stats["return_status"],
        )
    except RuntimeError:
        stats = opti.stats()
        return NaiveResult(
            False,
            float("nan"),
            float("nan"),
            time.perf_counter() - started,
            stats.get("return_status", "failed"),
        )
