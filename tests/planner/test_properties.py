"""Property tests over random feasible scenarios: every plan hits, clears, obeys its drag
model (eq. 2 by default) and the flight stack's limits."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from planner import ScenarioError, check_request

G = 9.80665
K_DRAG = 0.17


@st.composite
def scenarios(draw):
    vehicle_kg = 3.02
    payload_share = draw(st.floats(0.10, 0.25))  # of the total mass; T/W stays above 1
    release = draw(
        st.sampled_from(
            [
                {"model": "immediate"},
                {"model": "pump", "flow_kg_per_s": 2.0},
                {"model": "bucket"},
            ]
        )
    )
    return {
        "payload": {
            "mass_kg": round(vehicle_kg * payload_share / (1 - payload_share), 3),
            "release": release,
        },
        "environment": {
            "wind": {
                "speed_mps": draw(st.floats(0.0, 5.0)),
                "from_bearing_deg": draw(st.floats(0.0, 359.0)),
            },
            "terrain": {
                "grade_percent": draw(st.floats(0.0, 30.0)),
                "uphill_bearing_deg": draw(st.floats(0.0, 359.0)),
            },
        },
        "start": {
            "distance_m": draw(st.floats(30.0, 70.0)),
            "altitude_m": draw(st.floats(25.0, 40.0)),
        },
        "nodes": {"approach": 30, "release": 8, "recovery": 30},
        # Re-flown in the planning model itself: these are the plan's own properties.
        "truth_model": PLANNING_TRUTH,
        # No Monte Carlo: neither test reads it (the verification is the re-flight above),
        # and its 500 samples were half of a warm plan's CPU here.
        "risk": {"samples": 0},
    }


PLANNING_TRUTH = {
    "drag": "vector",
    "motor_time_constant_s": 0.0,
    "authority_thrust_fraction": 0.0,
    "pitch_rate_limit": False,
}
"""The truth model with every part off but eq. 2's drag: the default plan's own model."""


def _feasible(request) -> bool:
    try:
        check_request(request)
    except ScenarioError:
        return False
    return True


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios())
def test_every_plan_hits_the_target_and_keeps_its_clearance(planner, request_data):
    assume(_feasible(request_data))
    # Sampled finely, so that central differences resolve eq. 13 to 0.02 m/s^2.
    plan = planner.plan(request_data, max_wall_s=20.0).to_dict(dt_s=0.004)
    assert plan["status"] == "optimal", (plan["reason"], request_data)
    verification = plan["verification"]
    assert verification["miss_distance_m"] <= 0.5
    assert verification["min_clearance_m"] >= 3.0 - 0.05
    _samples_obey_eq13(plan)


def _samples_obey_eq13(plan):
    """Finite differences of the sampled trajectory against eq. 13, written out here."""
    request = plan["request"]
    psi = math.radians(plan["heading_deg"])
    xt = np.array([math.sin(psi), math.cos(psi)])
    wind = request["environment"]["wind"]
    b = math.radians(wind["from_bearing_deg"])
    w_xy = -wind["speed_mps"] * np.array([math.sin(b), math.cos(b)])
    terrain = request["environment"]["terrain"]
    u = math.radians(terrain["uphill_bearing_deg"])
    r = terrain["grade_percent"] / 100.0 * np.array([math.sin(u), math.cos(u)])
    w_along = float(w_xy @ xt)
    w_across = float(w_xy @ np.array([-xt[1], xt[0]]))
    w_up = float(r @ w_xy)
    k_theta = request["vehicle"]["pitch_gain_per_s"]

    s = plan["trajectory"]
    t = np.array([p["t_s"] for p in s])
    pos = np.array([p["position_m"] for p in s])
    vel = np.array([p["velocity_mps"] for p in s])
    along = vel[:, :2] @ xt
    # Node times from the stages (each stage has evenly spaced intervals, eq. 16):
    # the controls switch there, so differences must not straddle a node.
    nodes = np.unique(
        np.concatenate(
            [np.linspace(st["start_s"], st["end_s"], st["intervals"] + 1) for st in plan["stages"]]
        )
    )
    interval = np.searchsorted(nodes, t, side="right")
    checked = 0
    for i in range(1, len(s) - 2):
        before, here, after = s[i - 1], s[i], s[i + 1]
        if not interval[i - 1] == interval[i] == interval[i + 1]:
            continue
        dt = t[i + 1] - t[i - 1]
        # Position: dp/dt = v.
        assert np.allclose((pos[i + 1] - pos[i - 1]) / dt, vel[i], atol=0.002)
        m, theta = here["mass_kg"], here["pitch_rad"]
        # Eq. 2: the drag k |v - w| (v - w) over the whole airspeed, the crosswind's too
        # (the roll holds it: what is left of the thrust is in the plane, eq. 7).
        air = np.array([along[i] - w_along, -w_across, vel[i, 2] - w_up])
        speed = float(np.linalg.norm(air))
        thrust = math.sqrt(max(here["thrust_n"] ** 2 - (K_DRAG * speed * air[1]) ** 2, 0.0))
        ax = (thrust * math.sin(theta) - K_DRAG * speed * air[0]) / m
        az = (thrust * math.cos(theta) - K_DRAG * speed * air[2]) / m - G
        where = f"t = {here['t_s']:.3f} s, {here['stage']}"
        assert (along[i + 1] - along[i - 1]) / dt == pytest.approx(ax, abs=0.02), where
        assert (vel[i + 1, 2] - vel[i - 1, 2]) / dt == pytest.approx(az, abs=0.02), where
        dtheta = (after["pitch_rad"] - before["pitch_rad"]) / dt
        assert dtheta == pytest.approx(k_theta * (here["pitch_ref_rad"] - theta), abs=0.01), where
        checked += 1
    assert checked > len(s) // 3


@st.composite
def limited_scenarios(draw):
    """Random scenarios on a small mesh, with or without the stuck-payload branch, and the
    conventional drop planned too: every trajectory a plan carries."""
    base = draw(scenarios())
    base["nodes"] = {"approach": 14, "release": 4, "recovery": 14}
    base["safety"] = {"failsafe": draw(st.sampled_from(["none", "stuck_payload"]))}
    base["vehicle"] = {
        "min_thrust_fraction": draw(st.floats(0.05, 0.3)),
        "max_pitch_rate_deg_per_s": draw(st.floats(60.0, 300.0)),
    }
    return base


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(limited_scenarios())
def test_no_sample_breaks_the_flight_stacks_thrust_floor_or_pitch_rate(planner, request_data):
    assume(_feasible(request_data))
    plan = planner.plan(request_data, max_wall_s=20.0).to_dict()
    assume(plan["status"] == "optimal")
    vehicle = plan["request"]["vehicle"]
    floor = vehicle["min_thrust_fraction"] * vehicle["max_thrust_n"]
    rate_max = math.radians(vehicle["max_pitch_rate_deg_per_s"])
    k_theta = vehicle["pitch_gain_per_s"]
    stages = [(s["start_s"], s["end_s"], s["intervals"]) for s in plan["stages"]]
    trajectories = [("plan", plan["trajectory"], _nodes(stages))]
    if plan["failsafe_trajectory"] is not None:
        branch = plan["failsafe_trajectory"]
        counts = request_data["nodes"]
        intervals = counts["recovery"] + (counts["release"] if len(stages) == 3 else 0)
        branch_stages = [stages[0], (stages[0][1], branch[-1]["t_s"], intervals)]
        trajectories.append(("branch", branch, _nodes(branch_stages)))
    conventional = plan.get("conventional") or {}
    if conventional.get("trajectory"):
        trajectories.append(("conventional", conventional["trajectory"], None))
    for name, samples, nodes in trajectories:
        thrust = np.array([p["thrust_n"] for p in samples])
        pitch = np.array([p["pitch_rad"] for p in samples])
        reference = np.array([p["pitch_ref_rad"] for p in samples])
        t = np.array([p["t_s"] for p in samples])
        # The solver's tolerance: 10 mN of thrust, 0.1 % of the rate.
        assert thrust.min() >= floor - 0.01, (name, thrust.min(), floor)
        # Eq. 6's rate at every sample, and the samples' own finite differences within an
        # interval (across a node they also hold the coarse mesh's RK4 error of eq. 16).
        assert np.abs(k_theta * (reference - pitch)).max() <= rate_max * 1.001, name
        if nodes is None:
            continue
        interval = np.searchsorted(nodes, t, side="right")
        inside = (np.diff(t) > 1e-9) & (interval[1:] == interval[:-1])
        slope = np.abs(np.diff(pitch)[inside] / np.diff(t)[inside])
        assert slope.max() <= rate_max * 1.001, name


def _nodes(stages) -> np.ndarray:
    """The node times of (start, end, intervals) stages: evenly spaced in each (eq. 16)."""
    return np.unique(np.concatenate([np.linspace(a, b, n + 1) for a, b, n in stages]))
