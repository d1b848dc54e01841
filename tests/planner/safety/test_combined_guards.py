"""Both guards at once (safety.failsafe = stuck_payload with max_ground_contact_probability):
the plan meets its bound in an independent Monte Carlo of another seed and survives a
stuck payload.

The Monte Carlo here is this test's own, written from docs/risk.md's model and the plan's
JSON alone (its sampled trajectory as the open-loop commands and the tracker's reference),
not the product's simulator: its own draws, its own truth-model vehicle (eq. 2's vector
drag, the motors' first-order lag, attitude authority below 12 % of full thrust, the
220 deg/s pitch-rate limit), its own TV-LQR (Bryson's weights of docs/risk.md,
"Tracker"), its own predicted-impact trigger. Simplifications, each a test-only one: the
track is held across (the roll holds the whole crosswind drag), the Dryden gusts are
first-order on all three axes at the plan's mean airspeed.
"""

import math

import numpy as np
import pytest

from flight.finish import finish

G = 9.80665
BOUND = 0.01
SEED = 90210
"""Another seed than the planner's (risk.seed 1 and its rounds' 1 + i)."""
FLIGHTS = 2000


@pytest.fixture(scope="module")
def guarded(planner):
    request = {
        "payload": {"mass_kg": 0.85},
        "constraints": {"heading_deg": 0.0},
        "safety": {"failsafe": "stuck_payload", "max_ground_contact_probability": BOUND},
        "conventional": {"enabled": False},
        "risk": {"samples": 500},
    }
    result = planner.plan(request, max_wall_s=60.0)
    assert result.status == "optimal", result.reason
    return finish(result.to_dict())


def test_the_plan_reports_both_guards_met(guarded):
    safety = guarded["safety"]
    assert safety["met"] and safety["reached"] <= BOUND
    assert all(r["stuck_payload_survives"] is not None for r in safety["rounds"])
    assert safety["rounds"][-1]["stuck_payload_survives"]
    assert guarded["verification"]["survives_release_failure"]
    assert guarded["verdict"]["go"], guarded["verdict"]


def test_an_independent_monte_carlo_of_another_seed_meets_the_bound(guarded):
    contacts = _independent_monte_carlo(guarded, FLIGHTS, np.random.default_rng(SEED))
    share = contacts.mean()
    # The data must not show the share above the bound (the 95 % Wilson interval's low end).
    z = 1.96
    n = FLIGHTS
    low = (
        share + z * z / (2 * n) - z * math.sqrt(share * (1 - share) / n + z * z / (4 * n * n))
    ) / (1 + z * z / n)
    assert low <= BOUND, (contacts.sum(), n)


def test_an_independent_re_flight_of_the_branch_keeps_off_the_terrain(guarded):
    plane = _Plane(guarded)
    samples = guarded["failsafe_trajectory"]
    least = _open_loop_stuck(plane, samples)
    assert least > 0.0


# -- the test's own model (docs/risk.md) --------------------------------------------------


class _Plane:
    """The plan's plane T and vehicle, read from its JSON."""

    def __init__(self, plan):
        request = plan["request"]
        psi = math.radians(plan["heading_deg"])
        self.xt = np.array([math.sin(psi), math.cos(psi)])
        yt = np.array([-self.xt[1], self.xt[0]])
        wind = request["environment"]["wind"]
        b = math.radians(wind["from_bearing_deg"])
        w = -wind["speed_mps"] * np.array([math.sin(b), math.cos(b)])
        terrain = request["environment"]["terrain"]
        u = math.radians(terrain["uphill_bearing_deg"])
        r = terrain["grade_percent"] / 100.0 * np.array([math.sin(u), math.cos(u)])
        self.wind = np.array([w @ self.xt, w @ yt, r @ w])
        self.rise = float(r @ self.xt)
        v = request["vehicle"]
        self.m_uav, self.m_pyld = v["mass_kg"], request["payload"]["mass_kg"]
        self.k, self.k_theta = v["drag_k_kg_per_m"], v["pitch_gain_per_s"]
        self.usable = v["max_thrust_n"] * v["usable_thrust_fraction"]
        self.floor = v["max_thrust_n"] * v["min_thrust_fraction"]
        self.authority = 0.12 * v["max_thrust_n"]
        self.rate_max = math.radians(v["max_pitch_rate_deg_per_s"])
        self.t_rel = plan["release"]["time_s"]
        self.calm_w20 = max(wind["speed_mps"], 2.5)

    def states(self, samples):
        pos = np.array([s["position_m"] for s in samples])
        vel = np.array([s["velocity_mps"] for s in samples])
        pitch = np.array([s["pitch_rad"] for s in samples])
        return np.column_stack(
            [pos[:, :2] @ self.xt, vel[:, :2] @ self.xt, pos[:, 2], vel[:, 2], pitch]
        )


def _derivative(plane, x, ref, thrust, mass, k, k_theta, wind, truth=True):
    """Eq. 2 in plane T with the track held; with ``truth`` the authority and rate limit."""
    _, vx, _, vz, theta = x
    air = np.array([vx - wind[0], -wind[1] + 0.0 * vx, vz - wind[2]])
    speed = np.sqrt((air * air).sum(axis=0))
    drag = k * speed * air
    in_plane = np.sqrt(np.maximum(thrust * thrust - drag[1] * drag[1], 0.0))
    rate = k_theta * (ref - theta)
    if truth:
        share = np.clip(thrust / plane.authority, 0.0, 1.0)
        rate = share * np.clip(rate, -plane.rate_max, plane.rate_max)
    return np.array(
        [
            vx,
            (in_plane * np.sin(theta) - drag[0]) / mass,
            vz,
            (in_plane * np.cos(theta) - drag[2]) / mass - G,
            rate,
        ]
    )


def _step(plane, x, thrust0, ref, command, dt, mass, k, k_theta, wind, truth=True, tau=0.025):
    """One RK4 step under (``ref``, ``command``) held; the thrust follows the command by its
    lag's exact solution (``truth`` False: the planning model, the thrust at once)."""

    def thrust_at(s):
        if not truth:
            return command
        return command + (thrust0 - command) * np.exp(-s / tau)

    def f(state, s):
        return _derivative(plane, state, ref, thrust_at(s), mass, k, k_theta, wind, truth)

    k1 = f(x, 0.0)
    k2 = f(x + 0.5 * dt * k1, 0.5 * dt)
    k3 = f(x + 0.5 * dt * k2, 0.5 * dt)
    k4 = f(x + dt * k3, dt)
    return x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4), thrust_at(dt)


def _gains(plane, nominal, ref, in_plane, mass, dt):
    """TV-LQR about the nominal (Bryson: 2 m, 2 m/s, 0.3 m, 0.3 m/s, 0.3 rad; 0.2 rad, 4 N)."""
    n = len(dt)
    q = np.diag(1.0 / np.array([2.0, 2.0, 0.3, 0.3, 0.3]) ** 2)
    r = np.diag(1.0 / np.array([0.2, 4.0]) ** 2)
    h = np.array([1e-4, 1e-4, 1e-4, 1e-4, 1e-6, 1e-6, 1e-4])
    a_all, b_all = np.empty((n, 5, 5)), np.empty((n, 5, 2))
    drag_y = plane.k * np.abs(plane.wind[1]) * _speed(plane, nominal[:n])
    for i in range(7):
        moved = []
        for sign in (1.0, -1.0):
            z = np.vstack([nominal[:n].T, ref[None, :n], in_plane[None, :n]])
            z[i] += sign * h[i]
            total = np.hypot(z[6], drag_y)
            wind = plane.wind[:, None]
            x1, _ = _step(
                plane, z[:5], total, z[5], total, dt, mass, plane.k, plane.k_theta, wind, False
            )
            moved.append(x1)
        column = (moved[0] - moved[1]) / (2 * h[i])
        if i < 5:
            a_all[:, :, i] = column.T
        else:
            b_all[:, :, i - 5] = column.T
    gains = np.empty((n, 2, 5))
    p = q.copy()
    for j in range(n - 1, -1, -1):
        a, b = a_all[j], b_all[j]
        gain = np.linalg.solve(r * dt[j] + b.T @ p @ b, b.T @ p @ a)
        p = q * dt[j] + a.T @ p @ (a - b @ gain)
        p = 0.5 * (p + p.T)
        gains[j] = gain
    return gains


def _speed(plane, x):
    air = np.stack([x[:, 1] - plane.wind[0], -plane.wind[1] + 0 * x[:, 1], x[:, 3] - plane.wind[2]])
    return np.sqrt((air * air).sum(axis=0))


def _impact(plane, est):
    """The ideal ballistic landing along x_T of a payload let go at the estimate (eq. 12's G)."""
    px, vx, pz, vz = est
    # p_z + v_z t - g t^2 / 2 = rise (p_x + v_x t)
    a, b, c = -0.5 * G, vz - plane.rise * vx, pz - plane.rise * px
    t = (-b - np.sqrt(np.maximum(b * b - 4 * a * c, 0.0))) / (2 * a)
    return px + vx * t


def _draws(plane, n, rng):
    """The flights' draws (docs/risk.md, "Uncertainty model": the defaults)."""
    scale = np.clip(1.0 + 0.02 * rng.standard_normal(n), 0.5, 1.5)
    k = plane.k * np.maximum(1.0 + 0.08 * rng.standard_normal(n), 0.2)
    k_theta = plane.k_theta * np.maximum(1.0 + 0.125 * rng.standard_normal(n), 0.25)
    m_uav = plane.m_uav + 0.02 * rng.standard_normal(n)
    m_pyld = np.maximum(plane.m_pyld + 0.005 * rng.standard_normal(n), 0.0)
    latency = np.maximum(0.02 + 0.01 * rng.standard_normal(n), 0.0)
    # A calm plan's unknown wind: |N(0, 0.8)| from any bearing.
    error = np.abs(0.8 * rng.standard_normal(n))
    bearing = rng.uniform(0.0, 2 * math.pi, n)
    wind_error = np.array([error * np.cos(bearing), error * np.sin(bearing), np.zeros(n)])
    bias = np.array([0.75 * rng.standard_normal(n), 0.1 * rng.standard_normal(n)])
    return scale, k, k_theta, m_uav, m_pyld, latency, wind_error, bias


def _gust_step(plane, g, height_m, h, airspeed, rng):
    """Dryden low altitude, first order here: sigma_w = 0.1 W20 and its lengths at height h."""
    ft = np.maximum(height_m / 0.3048, 10.0)
    sigma_w = 0.1 * plane.calm_w20
    sigma_u = sigma_w / (0.177 + 0.000823 * ft) ** 0.4
    lengths = np.array([ft / (0.177 + 0.000823 * ft) ** 1.2] * 2 + [ft]) * 0.3048
    sigmas = np.array([sigma_u, sigma_u, np.full_like(ft, sigma_w)])
    decay = np.exp(-airspeed * h / lengths)
    noise = rng.standard_normal(g.shape)
    return g * decay + sigmas * np.sqrt(1.0 - decay * decay) * noise


def _independent_monte_carlo(plan, flights, rng):
    plane = _Plane(plan)
    samples = plan["trajectory"]
    t = np.array([s["t_s"] for s in samples])
    keep = np.append(np.diff(t) > 1e-9, True)
    samples = [s for s, k in zip(samples, keep, strict=True) if k]
    t = t[keep]
    dt = np.diff(t)
    nominal = plane.states(samples)
    ref = np.array([s["pitch_ref_rad"] for s in samples])
    total = np.array([s["thrust_n"] for s in samples])
    drag_y = plane.k * np.abs(plane.wind[1]) * _speed(plane, nominal)
    in_plane = np.sqrt(np.maximum(total**2 - drag_y**2, 0.0))
    mass_nom = np.array([s["mass_kg"] for s in samples])
    gains = _gains(plane, nominal, ref, in_plane, mass_nom[:-1], dt)

    n = flights
    scale, k, k_theta, m_uav, m_pyld, latency, wind_error, bias = _draws(plane, n, rng)
    gust = np.zeros((3, n))
    airspeed = max(float(np.mean(np.hypot(nominal[:, 1], nominal[:, 3]))), 1.0)

    x = np.repeat(nominal[0][:, None], n, axis=1)
    thrust = scale * total[0]
    release = np.full(n, np.inf)
    prediction = np.full(n, -np.inf)
    least = x[2] - plane.rise * x[0]
    for j in range(len(dt)):
        h = dt[j]
        height = x[2] - plane.rise * x[0]
        gust = _gust_step(plane, gust, height, h, airspeed, rng)
        wind = plane.wind[:, None] + wind_error + gust
        est = np.array(
            [
                x[0] + bias[0] + 0.05 * rng.standard_normal(n),
                x[1] + 0.1 * rng.standard_normal(n),
                x[2] + bias[1] + 0.05 * rng.standard_normal(n),
                x[3] + 0.1 * rng.standard_normal(n),
            ]
        )
        # The predicted-impact trigger: armed 0.5 s before the planned release.
        if t[j] >= plane.t_rel - 0.5:
            now = _impact(plane, est)
            armed = np.isinf(release)
            crossed = armed & (now >= 0.0) & np.isfinite(prediction)
            gap = np.where(crossed, now - prediction, 1.0)
            share = np.clip(np.where(crossed, -prediction / gap, 0.0), 0.0, 1.0)
            fire = crossed | (armed & (t[j] >= plane.t_rel + 0.5))
            release = np.where(fire, t[j] - h * (1 - share) * crossed + latency, release)
            prediction = now
        error_x = np.vstack([est, x[4][None, :]]) - nominal[j][:, None]
        u = np.array([[ref[j]], [in_plane[j]]]) - gains[j] @ error_x
        theta_ref = np.clip(u[0], -math.pi / 2, math.pi / 2)
        command = np.clip(
            np.hypot(np.clip(u[1], 0.0, plane.usable), drag_y[j]), plane.floor, plane.usable
        )
        loaded = np.clip((release - t[j]) / h, 0.0, 1.0)
        mass = 1.0 / (loaded / (m_uav + m_pyld) + (1.0 - loaded) / m_uav)
        x, thrust = _step(plane, x, thrust, theta_ref, scale * command, h, mass, k, k_theta, wind)
        least = np.minimum(least, x[2] - plane.rise * x[0])
    # After t_f: level off at the whole usable thrust until safe (3 s at most).
    mass = m_uav
    for _ in range(30):
        wind = plane.wind[:, None] + wind_error
        level = np.zeros(n)
        x, thrust = _step(
            plane, x, thrust, level, scale * plane.usable, 0.1, mass, k, k_theta, wind
        )
        least = np.minimum(least, x[2] - plane.rise * x[0])
    return least < 0.0


def _open_loop_stuck(plane, samples):
    """The branch's own commands flown with the payload aboard, no uncertainty, then level
    at the whole usable thrust: the least clearance."""
    t = np.array([s["t_s"] for s in samples])
    x = plane.states(samples)[0][:, None]
    thrust = np.array([samples[0]["thrust_n"]])
    mass = plane.m_uav + plane.m_pyld
    least = float(x[2, 0] - plane.rise * x[0, 0])
    wind = plane.wind[:, None]
    for j in range(len(t) - 1):
        h = t[j + 1] - t[j]
        if h <= 1e-9:
            continue
        ref = np.array([samples[j]["pitch_ref_rad"]])
        command = samples[j]["thrust_n"]
        x, thrust = _step(plane, x, thrust, ref, command, h, mass, plane.k, plane.k_theta, wind)
        least = min(least, float(x[2, 0] - plane.rise * x[0, 0]))
    for _ in range(60):
        level = np.zeros(1)
        x, thrust = _step(
            plane, x, thrust, level, plane.usable, 0.05, mass, plane.k, plane.k_theta, wind
        )
        least = min(least, float(x[2, 0] - plane.rise * x[0, 0]))
        if x[3, 0] >= 0.0 and plane.usable * math.cos(x[4, 0]) >= mass * G:
            break
    return least
