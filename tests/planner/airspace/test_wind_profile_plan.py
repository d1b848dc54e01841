"""A wind that changes with height, planned and flown (issue 34).

The plan flies the profile (the OCP at each node's height), the verifier and the Monte
Carlo fly it too. Checked against what needs no profile code: layers all alike and a power
law of exponent 0 give the uniform plan; a 1 ms SciPy re-flight of the plan's controls in
the profile (the law written out here) lands on the target, and the same controls in the
uniform wind at the reference speed do not; the payload's fall with drag through a
strong shear lands where SciPy's ``solve_ivp`` of that fall says.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from planner import Planner
from planner.model.constants import GRAVITY_MPS2
from planner.sim.payload_flight import Release, drag_landing
from planner.sim.profile_air import ProfileAir, perturbed_profile_air
from planner.terrain.site import PlaneLine

NODES = {"approach": 16, "release": 4, "recovery": 16}
WIND = {"speed_mps": 5.0, "from_bearing_deg": 120.0}
POWER = {"model": "power_law", "reference_height_m": 10.0, "exponent": 0.35}
REQUEST = {
    "payload": {"mass_kg": 0.85, "release": {"model": "immediate"}},
    "environment": {"wind": {**WIND, "profile": POWER}},
    "start": {"distance_m": 45.0, "altitude_m": 25.0},
    # Downwind: no crosswind, so the re-flight below needs no roll.
    "constraints": {"heading_deg": 300.0},
    "nodes": NODES,
    "risk": {"samples": 0},
    "conventional": {"enabled": False},
}


@pytest.fixture(scope="module")
def planner() -> Planner:
    return Planner(helper=False, library=False)


@pytest.fixture(scope="module")
def power_plan(planner) -> dict:
    return planner.plan(REQUEST, max_wall_s=60.0).to_dict()


def _with_wind(request: dict, wind: dict) -> dict:
    out = copy.deepcopy(request)
    out["environment"]["wind"] = wind
    return out


def _numbers(value, path="") -> dict[str, float]:
    """Every number of a plan's JSON by its path, without the solver's figures and ids."""
    if isinstance(value, dict):
        skip = {"solver", "request", "solution", "id", "created_at", "timings"}
        out: dict[str, float] = {}
        for key, item in value.items():
            if key not in skip and not key.endswith("_ms"):
                out.update(_numbers(item, f"{path}.{key}"))
        return out
    if isinstance(value, list):
        out = {}
        for i, item in enumerate(value):
            out.update(_numbers(item, f"{path}[{i}]"))
        return out
    if isinstance(value, bool) or not isinstance(value, int | float):
        return {}
    return {path: float(value)}


def _assert_same_plan(a: dict, b: dict, tolerance: float = 1e-6) -> None:
    left, right = _numbers(a), _numbers(b)
    assert left.keys() == right.keys()
    worst = max((abs(left[k] - right[k]) / max(1.0, abs(right[k])), k) for k in left if k in right)
    assert worst[0] < tolerance, worst


def test_layers_all_alike_plan_the_uniform_plan_and_its_monte_carlo(planner):
    """Three layers of one speed and bearing against the uniform wind: the plan, its
    re-flight, abort gate, and the Monte Carlo (its perturbation then equals the uniform
    wind's speed and bearing errors), within 1e-6."""
    base = {**REQUEST, "risk": {"samples": 24, "seed": 5}}
    base = {**base, "uncertainty": {"payload_ballistic_coefficient_kg_per_m2": 40.0}}
    uniform = planner.plan(_with_wind(base, WIND), max_wall_s=60.0).to_dict()
    layers = [{"height_m": h, **WIND} for h in (2.0, 15.0, 60.0)]
    layered_wind = {"profile": {"model": "layers", "layers": layers}}
    layered = planner.plan(_with_wind(base, layered_wind), max_wall_s=60.0).to_dict()
    assert uniform["status"] == layered["status"] == "optimal"
    assert layered["risk"]["open_loop"]["cep90_m"] > 0.0
    _assert_same_plan(layered, uniform)


def test_a_power_law_of_exponent_zero_is_the_uniform_wind(planner, power_plan):
    still = {**WIND, "profile": {**POWER, "exponent": 0.0}}
    flat = planner.plan(_with_wind(REQUEST, still), max_wall_s=60.0).to_dict()
    uniform = planner.plan(_with_wind(REQUEST, WIND), max_wall_s=60.0).to_dict()
    _assert_same_plan(flat, uniform)
    # ... and the shear is flown: the 0.35 law's plan is another plan.
    moved = np.subtract(power_plan["release"]["position_m"], uniform["release"]["position_m"])
    assert np.abs(moved).max() > 0.2
    assert abs(power_plan["cost"]["total"] - uniform["cost"]["total"]) > 0.01


def _law(z: float) -> float:
    """The power law's speed at z (m/s), written out."""
    return WIND["speed_mps"] * (max(z, 0.5) / POWER["reference_height_m"]) ** POWER["exponent"]


def _reflown_landing(plan: dict, wind_along) -> float:
    """The plan's controls flown by solve_ivp at 1 ms in the planning model (eq. 2's drag,
    eq. 6, eq. 8's mass step) with the tailwind ``wind_along(height)`` (level ground, no
    crosswind), then the payload's ideal fall from the release state: its p_x at the
    ground."""
    request = plan["request"]
    vehicle = request["vehicle"]
    k, k_theta = vehicle["drag_k_kg_per_m"], vehicle["pitch_gain_per_s"]
    assert vehicle["drag_model"] == "vector"
    m_uav, m_p = vehicle["mass_kg"], request["payload"]["mass_kg"]
    thrust_max = vehicle["max_thrust_n"] * vehicle["usable_thrust_fraction"]
    solution = plan["solution"]
    n = solution["approach"] + solution["release"] + solution["recovery"]
    w = np.array(solution["w"])
    x0 = w[:5]
    controls = w[5 * (n + 1) : 5 * (n + 1) + 2 * n].reshape(n, 2)
    ends = [s["end_s"] for s in plan["stages"]]
    counts = [s["intervals"] for s in plan["stages"]]
    starts = [0.0, *ends[:-1]]
    node_times = np.concatenate(
        [np.linspace(a, b, c + 1)[:-1] for a, b, c in zip(starts, ends, counts, strict=True)]
    )
    t_rel = plan["release"]["time_s"]
    release_node = int(np.argmin(np.abs(node_times - t_rel)))

    def rhs(t, x, theta_ref, thrust, mass):
        _, vx, pz, vz, theta = x
        air = vx - wind_along(pz)
        speed = math.sqrt(air * air + vz * vz + 1e-4)
        ax = (thrust * math.sin(theta) - k * speed * air) / mass
        az = (thrust * math.cos(theta) - k * speed * vz) / mass - GRAVITY_MPS2
        return [vx, ax, vz, az, k_theta * (theta_ref - theta)]

    x = x0.copy()
    for j in range(release_node):
        t0 = node_times[j]
        t1 = node_times[j + 1]
        out = solve_ivp(
            rhs,
            (t0, t1),
            x,
            args=(controls[j, 0], controls[j, 1] * thrust_max, m_uav + m_p),
            rtol=1e-9,
            atol=1e-9,
            max_step=1e-3,
        )
        x = out.y[:, -1]
    px, vx, pz, vz, _ = x
    fall = (vz + math.sqrt(vz * vz + 2.0 * GRAVITY_MPS2 * pz)) / GRAVITY_MPS2
    return px + vx * fall


def test_the_plan_reflown_at_1_ms_in_the_profile_lands_on_the_target(power_plan):
    assert power_plan["status"] == "optimal"
    # Downwind at 300 deg of a wind from 120: the whole wind is a tailwind.
    in_profile = _reflown_landing(power_plan, _law)
    in_uniform = _reflown_landing(power_plan, lambda z: WIND["speed_mps"])
    assert abs(in_profile) < 0.05
    assert abs(in_uniform) > 0.3  # the profile is what the plan flew


def test_the_verifier_reflies_the_profile(planner):
    """The verifier's re-flight in the planning model (the truth model's parts off) lands
    on the target in the profile: its flight steps fly the wind at each height."""
    off = {"motor_time_constant_s": 0.0, "authority_thrust_fraction": 0.0}
    request = {**REQUEST, "truth_model": {**off, "pitch_rate_limit": False}}
    plan = planner.plan(request, max_wall_s=60.0).to_dict()
    assert plan["verification"]["miss_distance_m"] < 0.05
    assert plan["verification"]["max_state_error_m"] < 0.05


def test_the_monte_carlo_flies_the_profile(planner):
    request = {**REQUEST, "risk": {"samples": 32, "seed": 2}}
    request["uncertainty"] = {"payload_ballistic_coefficient_kg_per_m2": 25.0}
    request["environment"] = {
        "wind": {**WIND, "profile": {"model": "log_law", "roughness_length_m": 0.1}}
    }
    plan = planner.plan(request, max_wall_s=60.0).to_dict()
    risk = plan["risk"]["open_loop"]
    figures = [
        risk["cep50_m"],
        risk["cep90_m"],
        risk["landing_along_m"]["std"],
        risk["min_clearance_m"]["p50"],
        risk["ground_contact_probability"]["estimate"],
    ]
    assert np.all(np.isfinite(figures))
    assert risk["cep90_m"] >= risk["cep50_m"] > 0.0
    calm = planner.plan(
        {**request, "uncertainty": {**request["uncertainty"], "wind_speed_error_sigma_mps": 0.0}},
        max_wall_s=60.0,
    ).to_dict()
    # The sampled speed error scales the profile: without it the landings spread less.
    assert calm["risk"]["open_loop"]["landing_along_m"]["std"] < risk["landing_along_m"]["std"]


def test_a_payload_falls_through_a_strong_shear_as_solve_ivp_says():
    """A 0.6 power law (12 m/s at 10 m) across and along the fall, the parcel released at
    20 m: the Monte Carlo's drag fall lands within 0.05 m of SciPy's."""
    beta, rho, alpha, speed = 8.0, 1.225, 0.6, 12.0
    heading = (0.0, 1.0)  # north
    bearing = math.radians(225.0)  # from the south-west: along and across
    east, north = -speed * math.sin(bearing), -speed * math.cos(bearing)
    profile = ProfileAir(
        "power_law", (10.0, alpha), (east, north), (0.0, 0.0), heading, PlaneLine(0.0), 0.0, speed
    )
    release = Release(
        np.array([-8.0]),
        np.array([1.0]),
        np.array([20.0]),
        np.array([6.0]),
        np.array([0.0]),
        np.array([-1.0]),
    )

    def wind(s):
        return np.array(perturbed_profile_air(profile, s[0], s[1], s[2], np.ones(1), np.zeros(1)))

    landed = drag_landing(release, wind, beta, rho, 0.0, 0.0)

    def fall(sheared: bool) -> tuple[float, float]:
        def rhs(t, s):
            factor = (max(s[2], 0.5) / 10.0) ** alpha if sheared else 1.0  # written out
            air = s[3:] - np.array([north * factor, -east * factor, 0.0])  # along N, across W
            drag = -rho / (2.0 * beta) * np.linalg.norm(air) * air
            return np.concatenate([s[3:], drag - np.array([0.0, 0.0, 9.80665])])

        def ground(t, s):
            return s[2]

        ground.terminal, ground.direction = True, -1
        s0 = [-8.0, 0.0, 20.0, 1.0, -1.0, 6.0]  # p_x, p_y, p_z, v_x, v_y, v_z
        out = solve_ivp(rhs, (0.0, 10.0), s0, events=ground, rtol=1e-10, atol=1e-10)
        return float(out.y_events[0][0][0]), float(out.y_events[0][0][1])

    x, y = fall(sheared=True)
    assert GRAVITY_MPS2 == pytest.approx(9.80665)
    assert math.hypot(landed.along[0] - x, landed.across[0] - y) < 0.05
    # The shear is what moved it: in the reference wind at every height it lands metres off.
    assert math.hypot(*np.subtract(fall(sheared=False), (x, y))) > 2.0


_PROFILES = st.one_of(
    st.builds(
        lambda z, a: {"model": "power_law", "reference_height_m": z, "exponent": a},
        st.floats(2.0, 50.0),
        st.floats(0.0, 0.6),
    ),
    st.builds(
        lambda z, z0: {"model": "log_law", "reference_height_m": z, "roughness_length_m": z0},
        st.floats(2.0, 50.0),
        st.floats(0.001, 1.0),
    ),
    st.lists(
        st.tuples(st.floats(0.0, 40.0), st.floats(0.0, 15.0), st.floats(0.0, 359.0)),
        min_size=2,
        max_size=5,
        unique_by=lambda layer: round(layer[0], 1),
    ).map(
        lambda layers: {
            "model": "layers",
            "layers": [
                {"height_m": h, "speed_mps": s, "from_bearing_deg": b} for h, s, b in sorted(layers)
            ],
        }
    ),
)


@settings(max_examples=15, deadline=None)
@given(
    _PROFILES,
    st.floats(-60.0, 0.0),
    st.floats(0.0, 60.0),
    st.floats(0.0, 359.0),
    st.floats(0.0, 40.0),
)
def test_the_ocp_and_the_monte_carlo_meet_one_wind(profile, px, pz, heading_deg, grade):
    """The OCP's wind at a state (symbols, its numbers packed into p) is the Monte Carlo's
    unperturbed one (numbers) and the profile's own ``wind_at``, on a sloped plane."""
    import casadi as ca

    from planner.airspace.wind_profile import wind_at
    from planner.model.environment import in_plane, terrain_gradient, unit_vector
    from planner.model.scenario import Scenario
    from planner.ocp.parameters import OcpParameters
    from planner.ocp.shooting import PlaneVehicle
    from planner.ocp.values import scenario_values, shape_for
    from planner.terrain.site import PlaneLine

    layered = profile["model"] == "layers"
    speed = 0.0 if layered else 6.0
    wind = {"profile": profile} if layered else {"speed_mps": 6.0, "from_bearing_deg": 200.0}
    wind["profile"] = profile
    terrain = {"grade_percent": grade, "uphill_bearing_deg": 30.0}
    scenario = Scenario.from_dict(
        {"payload": {"mass_kg": 0.5}, "environment": {"wind": wind, "terrain": terrain}}
    )
    heading = unit_vector(heading_deg)
    shape = shape_for(scenario, scenario.nodes, heading_free=False)
    p = scenario_values(scenario, heading_xy=heading).pack(shape)
    symbols = ca.SX.sym("p", len(p))
    state = ca.SX.sym("x", 5)
    par = OcpParameters.symbols(symbols, shape)
    vehicle = PlaneVehicle(
        par, (par.heading_e, par.heading_n), shape.release_class, shape.wind_profile
    )
    plane = vehicle.plane_at([state[i] for i in range(5)])
    f = ca.Function("w", [state, symbols], [ca.vertcat(plane.wind_along, plane.wind_across)])
    ocp = np.array(f([px, 0.0, pz, 0.0, 0.0], p)).ravel()
    gradient = terrain_gradient(scenario.environment.terrain)
    rise = gradient[0] * heading[0] + gradient[1] * heading[1]
    air = ProfileAir(
        shape.wind_profile,
        tuple(p[-len(par.wind_profile) :]),
        (par_value(p, "wind_e", shape), par_value(p, "wind_n", shape)),
        gradient,
        heading,
        PlaneLine(rise),
        0.0,
        speed,
    )
    along, across, _ = perturbed_profile_air(
        air, np.array([px]), np.zeros(1), np.array([pz]), np.ones(1), np.zeros(1)
    )
    own = in_plane(wind_at(scenario.environment.wind, pz - rise * px), gradient, heading)
    np.testing.assert_allclose(ocp, [along[0], across[0]], atol=1e-9)
    np.testing.assert_allclose(ocp, [own.wind_along, own.wind_across], atol=1e-9)


def par_value(p: np.ndarray, name: str, shape) -> float:
    from planner.ocp.parameters import OcpParameters

    return float(p[OcpParameters.names(shape).index(name)])


def test_a_profile_plan_round_trips_and_re_plans_from_its_json(planner, power_plan):
    """The stored plan keeps its profile; planning its own request gives it again; a
    re-plan of the stored plan flies the profile (its problem's shape), and with a measured
    wind (uniform) that wind."""
    import schemas

    stored = schemas.Plan.model_validate(power_plan).model_dump(mode="json")
    assert stored["request"]["environment"]["wind"]["profile"]["exponent"] == POWER["exponent"]
    again = planner.plan(stored["request"], max_wall_s=60.0).to_dict()
    _assert_same_plan(again, power_plan)
    sample = min(stored["trajectory"], key=lambda s: abs(s["t_s"] - 0.3))
    state = {k: sample[k] for k in ("position_m", "velocity_mps", "pitch_rad")}
    replan = planner.replan(stored, {"state": state}).to_dict()
    assert replan["status"] == "optimal"
    # From a state on the plan the re-plan's release is the plan's, to its mesh (a uniform
    # wind's re-plan moves it 0.1 m too); a weaker measured wind moves it further.
    np.testing.assert_allclose(
        replan["release"]["position_m"], power_plan["release"]["position_m"], atol=0.25
    )
    weaker = {"speed_mps": 3.0, "from_bearing_deg": 120.0}
    measured = planner.replan(stored, {"state": state, "wind": weaker}).to_dict()
    assert measured["status"] == "optimal"
    assert measured["request"]["environment"]["wind"]["profile"] is None
    moved = np.subtract(measured["release"]["position_m"], power_plan["release"]["position_m"])
    assert np.abs(moved).max() > 0.5
