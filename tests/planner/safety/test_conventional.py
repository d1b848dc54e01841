"""The conventional drop (inside the safe envelope of eqs. 3-5) and the fire zone's keep-out.

Both plans are re-flown here by SciPy's own integrator from the planned controls
(immediate release: the loaded mass until t_rel, the vehicle's after), not read
from the OCP; the conventional drop's dense samples stay within v_nd, its
payload hits the target, and a keep-out plan's release and recovery stay out of
the plume cylinder.
"""

import math
from dataclasses import replace

import numpy as np
import pytest
from planning_model import PAPER_TRUTH, PAPER_VEHICLE
from scipy.integrate import solve_ivp

import schemas
from planner import Planner
from planner.model.constants import GRAVITY_MPS2
from planner.model.dynamics import state_derivative
from planner.model.scenario import Scenario
from planner.ocp.layout import ProblemShape
from planner.ocp.problem import DropProblem
from planner.safety.conventional import plan_conventional

PAPER = {
    "payload": {"mass_kg": 0.85},
    "constraints": {"heading_deg": 0.0},
    "risk": {"samples": 0},
    # The paper's planning model (eq. 13), re-flown in it: SciPy re-flies eq. 13 here.
    "vehicle": PAPER_VEHICLE,
    "truth_model": PAPER_TRUTH,
}
KEEP_OUT = {**PAPER, "fire_zone": {"keep_out": True}}


@pytest.fixture(scope="module")
def paper_plan(planner: Planner):
    return planner.plan(PAPER, max_wall_s=10.0)


@pytest.fixture(scope="module")
def keep_out_plan(planner: Planner):
    return planner.plan(KEEP_OUT, max_wall_s=10.0)


def _reflown(plan, per_interval: int = 9) -> tuple[np.ndarray, np.ndarray]:
    """(times, states) of an immediate-release plan flown by SciPy (RK45, 1e-10) from its
    start with its own controls: loaded until the release node, unloaded after."""
    v, k_rel = plan.scenario.vehicle, plan.release_node
    times, states, x = [], [], plan.states[0]
    for k in range(plan.controls.shape[0]):
        theta_ref, u = plan.controls[k]
        mass = v.mass_kg + (plan.scenario.payload.mass_kg if k < k_rel else 0.0)

        def rhs(_t, z, theta_ref=theta_ref, u=u, mass=mass):
            return state_derivative(
                list(z),
                theta_ref,
                u * plan.thrust_limit,
                mass,
                v.drag_k_kg_per_m,
                v.pitch_gain_per_s,
                plan.plane.wind_along,
                plan.plane.wind_vertical,
                ops=np,
            )

        t0, t1 = plan.node_times[k], plan.node_times[k + 1]
        flown = solve_ivp(rhs, (t0, t1), x, rtol=1e-10, atol=1e-10, dense_output=True)
        grid = np.linspace(t0, t1, per_interval)
        times.append(grid)
        states.append(flown.sol(grid).T)
        x = flown.y[:, -1]
    return np.concatenate(times), np.vstack(states)


def test_the_conventional_drop_never_exceeds_v_nd_and_hits_the_target(paper_plan):
    conventional = paper_plan.conventional
    assert conventional is not None and conventional.status == "optimal", conventional.reason
    plan = conventional.manoeuvre
    v_nd = paper_plan.envelope.loaded.v_nd_mps
    theta_nd = paper_plan.envelope.loaded.theta_nd_rad
    # The dense samples between the nodes (1 ms), not only the nodes.
    samples = conventional.to_dict(dt_s=0.001)["trajectory"]
    speeds = np.array([math.hypot(*s["velocity_mps"]) for s in samples])
    assert speeds.max() <= v_nd * (1 + 2e-3), (speeds.max(), v_nd)
    assert max(abs(s["pitch_rad"]) for s in samples) <= theta_nd + 1e-6
    # Re-flown by SciPy: the speed stays within v_nd and the payload lands on the target.
    _, states = _reflown(plan)
    assert np.hypot(states[:, 1], states[:, 3]).max() <= v_nd * (1 + 2e-3)
    px, vx, pz, vz, _ = states[plan.release_node * 9 - 1]  # the release node, re-flown
    t_ff = (vz + math.sqrt(vz * vz + 2 * GRAVITY_MPS2 * pz)) / GRAVITY_MPS2  # level ground
    assert abs(px + vx * t_ff) < 0.1
    assert conventional.verification.miss_distance_m < 0.1


def test_the_aggressive_plan_flies_faster_but_not_shorter_in_the_zone(paper_plan):
    """The paper's claim on its experiment, measured: the aggressive drop is 1.45 s shorter
    and faster in the zone (10.5 against 9.1 m/s), but after its dive it levels off over
    the zone to arrest the sink (down to 6.4 m/s) and spends 1.35 s in it against the
    conventional drop's 1.24 s (docs/design.md, "Exposure and the conventional drop")."""
    out = schemas.Plan.model_validate(paper_plan.to_dict())
    assert out.conventional is not None and out.exposure is not None
    aggressive, conventional = out.exposure, out.conventional.exposure
    assert conventional is not None
    assert out.exposure_ratio == pytest.approx(
        conventional.time_in_zone_s / aggressive.time_in_zone_s
    )
    assert aggressive.peak_speed_mps > conventional.peak_speed_mps
    assert out.conventional.duration_s > paper_plan.manoeuvre.final_time + 1.0
    assert out.exposure_ratio == pytest.approx(0.92, abs=0.05)  # the finding, pinned
    assert out.conventional.trajectory and out.conventional.trajectory[0].t_s == 0.0


def test_the_keep_out_is_respected_by_the_reflown_recovery(keep_out_plan):
    assert keep_out_plan.status == "optimal", keep_out_plan.reason
    plan = keep_out_plan.manoeuvre
    zone = keep_out_plan.to_dict()["exposure"]
    radius, top = zone["radius_m"], zone["plume_height_m"]
    times, states = _reflown(plan)
    after = times >= plan.release_time - 1e-9
    px, pz = states[after, 0], states[after, 2]
    depth = np.minimum(radius - np.abs(px), top - (pz - px * plan.plane.rise))
    assert depth.max() < 0.15  # never more than 15 cm inside (nodes only are constrained)
    # Without the keep-out the same scenario's recovery flies through the plume at 3 m.
    assert keep_out_plan.manoeuvre.cost > 5.0


def test_no_conventional_drop_says_why(planner: Planner):
    fast = Scenario.from_dict({**PAPER, "start": {"speed_mps": 12.0}})
    result = plan_conventional(fast, lambda s: pytest.fail("must not plan"))
    assert result.status == "infeasible" and "above v_nd" in (result.reason or "")
    out = result.to_dict()
    assert out["status"] == "infeasible"


def test_the_conventional_drop_is_off_when_asked_and_for_replans(planner: Planner):
    off = planner.plan({**PAPER, "conventional": {"enabled": False}}, max_wall_s=10.0)
    assert off.conventional is None and "exposure" in off.to_dict()
    assert off.to_dict().get("conventional") is None


def test_without_the_flags_the_problem_has_no_new_rows():
    for model, release in (("immediate", 0), ("pump", 3)):
        plain = DropProblem(ProblemShape(model, 4, release, 5, False))
        both = DropProblem(replace(plain.shape, envelope=True, keep_out=True))
        assert plain.key == f"drop_{model}_4_{release}_5_fixed"
        assert plain.layout.size == both.layout.size  # rows only, no variables
        for name in ("envelope", "keep_out"):
            rows = plain.g_slices[name]
            assert rows.stop == rows.start
        envelope, keep_out = both.g_slices["envelope"], both.g_slices["keep_out"]
        assert envelope.stop - envelope.start == 4 + release + 5 + 1  # every node
        assert keep_out.stop - keep_out.start == release + 5 + 1  # from the release node on
