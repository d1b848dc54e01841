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


@dataclass
class _Scenario:
    """The numbers of one request that the transcription uses."""

    model: str
    release: dict
    start: dict
    con: dict
    w: dict
    n_app: int
    n_rel: int
    n_rec: int
    n: int
    m_uav: float
    m_p: float
    f_max: float
    k: float
    k_theta: float
    wind: tuple[float, float]
    r: tuple[float, float]


@dataclass
class _Vars:
    """The decision variables and the wind and terrain seen along the heading."""

    X: ca.MX
    U: ca.MX
    dt: ca.MX
    t_ff: ca.MX
    x_t: ca.MX
    mass: ca.MX | None
    w_par: ca.MX
    w_perp: ca.MX
    w_up: ca.MX
    rise: ca.MX


def _scenario(request: dict) -> _Scenario:
    """Read the scenario's numbers (stages, masses, thrust, drag, wind, slope) from the request."""
    v = request["vehicle"]
    payload = request["payload"]
    release = payload["release"]
    env = request["environment"]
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
    return _Scenario(
        model=model,
        release=release,
        start=request["start"],
        con=request["constraints"],
        w=request["weights"],
        n_app=n_app,
        n_rel=n_rel,
        n_rec=n_rec,
        n=n,
        m_uav=m_uav,
        m_p=m_p,
        f_max=f_max,
        k=k,
        k_theta=k_theta,
        wind=wind,
        r=r,
    )


def _variables(opti: ca.Opti, s: _Scenario) -> _Vars:
    """Create the decision variables and project the wind and the slope on the heading x_T."""
    n, wind, r = s.n, s.wind, s.r
    X = opti.variable(5, n + 1)
    U = opti.variable(2, n)
    dt = opti.variable(3)
    t_ff = opti.variable()
    x_t = opti.variable(2)
    mass = opti.variable(n + 1) if s.model != "immediate" else None

    w_par = wind[0] * x_t[0] + wind[1] * x_t[1]
    w_perp = -wind[0] * x_t[1] + wind[1] * x_t[0]
    w_up = r[0] * wind[0] + r[1] * wind[1]
    rise = r[0] * x_t[0] + r[1] * x_t[1]
    return _Vars(X, U, dt, t_ff, x_t, mass, w_par, w_perp, w_up, rise)


def _shooting(opti: ca.Opti, s: _Scenario, V: _Vars) -> None:
    """Add the RK4 multiple-shooting dynamics (eqs. 6-11) and the release's mass constraints."""
    model, release, k, k_theta, m_uav, m_p = s.model, s.release, s.k, s.k_theta, s.m_uav, s.m_p
    n_app, n_rel, n = s.n_app, s.n_rel, s.n
    X, U, dt, mass = V.X, V.U, V.dt, V.mass
    w_par, w_perp, w_up = V.w_par, V.w_perp, V.w_up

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


def _constraints_and_cost(opti: ca.Opti, s: _Scenario, V: _Vars) -> None:
    """Add the ballistic, clearance, bound, start and terminal constraints and the cost."""
    start, con, w, n_app, n_rel, n_rec, n = s.start, s.con, s.w, s.n_app, s.n_rel, s.n_rec, s.n
    X, U, dt, t_ff, x_t = V.X, V.U, V.dt, V.t_ff, V.x_t
    rel = X[:, n_app]
    opti.subject_to(rel[0] + rel[1] * t_ff == 0)  # G
    opti.subject_to(rel[2] + rel[3] * t_ff - G / 2 * t_ff**2 == 0)
    opti.subject_to(t_ff >= 0)
    opti.subject_to(X[2, :] - X[0, :] * V.rise >= con["min_clearance_m"])  # H, eq. 18
    opti.subject_to(ca.sumsqr(x_t) == 1)
    opti.subject_to(opti.bounded(-math.pi / 2, X[4, :], math.pi / 2))
    opti.subject_to(opti.bounded(-math.pi / 2, U[0, :], math.pi / 2))
    opti.subject_to(opti.bounded(1e-3, U[1, :], s.f_max))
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


def _initial_guess(opti: ca.Opti, sc: _Scenario, V: _Vars) -> None:
    """Set the initial guess: a straight line past the target at hovering thrust, heading north."""
    start, n, X = sc.start, sc.n, V.X
    # Straight line from the start to 20 m past the target, hovering thrust.
    for i in range(n + 1):
        s = i / n
        opti.set_initial(
            X[:, i], [-start["distance_m"] * (1 - s) + 20 * s, 5.0, start["altitude_m"], 0.0, 0.3]
        )
    opti.set_initial(V.U[0, :], 0.3)
    opti.set_initial(V.U[1, :], 0.9 * sc.f_max)
    opti.set_initial(V.dt, 0.1)
    opti.set_initial(V.t_ff, 1.0)
    opti.set_initial(V.x_t, [0.0, 1.0])
    if V.mass is not None:
        opti.set_initial(V.mass, sc.m_uav + sc.m_p / 2)


def _solve(opti: ca.Opti, V: _Vars, started: float) -> NaiveResult:
    """Solve with IPOPT's defaults and report the outcome, the cost and the heading."""
    opti.solver(
        "ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes", "max_wall_time": 30.0}
    )
    try:
        sol = opti.solve()
        stats = sol.stats()
        xt = sol.value(V.x_t)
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


def solve_naive(request: dict) -> NaiveResult:
    """Build and solve one request (``schemas.PlanRequest`` dumped) the naive way."""
    started = time.perf_counter()
    s = _scenario(request)
    opti = ca.Opti()
    V = _variables(opti, s)
    _shooting(opti, s, V)
    _constraints_and_cost(opti, s, V)
    _initial_guess(opti, s, V)
    return _solve(opti, V, started)
