"""Stuck-payload-survivable plans (safety.failsafe = stuck_payload, issue 18).

The failure branch is re-flown here by SciPy's own integrator from the planned
controls, not read from the OCP; the nominal part still hits the target; where
no branch survives, the plan is infeasible with the largest payload, and a plan
at that payload exists.
"""

import re

import numpy as np
import pytest
from planning_model import PAPER_TRUTH, PAPER_VEHICLE, PLANNING_TRUTH
from scipy.integrate import solve_ivp

import schemas
from planner import Planner
from planner.model.dynamics import state_derivative
from planner.ocp.layout import ProblemShape
from planner.ocp.problem import DropProblem

FAILSAFE = {"failsafe": "stuck_payload"}
PAPER_MODEL = {"vehicle": PAPER_VEHICLE, "truth_model": PAPER_TRUTH}
"""The paper's planning model (eq. 13), re-flown in it: these tests check the branch's maths
against SciPy's eq. 13, and the paper's 7th flight crashes in it."""
PAPER = {"payload": {"mass_kg": 0.85}, "constraints": {"heading_deg": 0.0}, **PAPER_MODEL}
HEADWIND = {
    "payload": {"mass_kg": 0.95},
    "environment": {"wind": {"speed_mps": 8.2, "from_bearing_deg": 0.0}},
    "constraints": {"heading_deg": 0.0},
    "truth_model": PLANNING_TRUTH,
}
"""Into 8.2 m/s of headwind the loaded vehicle can barely fly level (eq. 2): its approach
must sink, and with 0.95 kg no sink it can still arrest was found."""


@pytest.fixture(scope="module")
def failsafe_plan(planner: Planner):
    return planner.plan({**PAPER, "safety": FAILSAFE}, max_wall_s=10.0)


def _reflown_branch(plan) -> tuple[np.ndarray, np.ndarray]:
    """(times, states) of the branch flown by SciPy (RK45, tight tolerances) from the
    start with the branch's own controls and the whole payload aboard."""
    branch, v = plan.failsafe, plan.scenario.vehicle
    mass = v.mass_kg + plan.scenario.payload.mass_kg
    times, states, x = [], [], branch.states[0]
    for k in range(branch.intervals):
        theta_ref, u = branch.controls[k]

        def rhs(_t, z, theta_ref=theta_ref, u=u):
            return state_derivative(
                list(z),
                theta_ref,
                u * branch.thrust_limit,
                mass,
                v.drag_k_kg_per_m,
                v.pitch_gain_per_s,
                branch.plane.wind_along,
                branch.plane.wind_vertical,
                ops=np,
            )

        t0, t1 = branch.node_times[k], branch.node_times[k + 1]
        flown = solve_ivp(rhs, (t0, t1), x, rtol=1e-10, atol=1e-10, dense_output=True)
        grid = np.linspace(t0, t1, 9)
        times.append(grid)
        states.append(flown.sol(grid).T)
        x = flown.y[:, -1]
    return np.concatenate(times), np.vstack(states)


def test_the_branch_reflown_with_the_payload_keeps_the_clearance(failsafe_plan):
    assert failsafe_plan.status == "optimal", failsafe_plan.reason
    plan = failsafe_plan.manoeuvre
    h_min = plan.scenario.constraints.min_clearance_m
    times, states = _reflown_branch(plan)
    clearance = states[:, 2] - states[:, 0] * plan.plane.rise
    assert clearance.min() >= h_min - 0.05
    assert states[-1, 3] >= -0.05  # it ends climbing, or all but
    # The verifier says the same, from its own re-flight of the branch.
    v = failsafe_plan.verification
    assert not v.failure_hits_terrain
    assert v.failure_min_clearance_m >= h_min - 0.05
    # And the branch left the release node: past t_rel it is the failsafe stage, loaded.
    branch = plan.failsafe
    assert branch.states[plan.release_node].tolist() == plan.states[plan.release_node].tolist()
    assert set(branch.stage_names[plan.release_node :]) == {"failsafe"}


def test_the_nominal_part_still_hits_the_target(failsafe_plan, planner: Planner):
    v = failsafe_plan.verification
    assert v.miss_distance_m < 0.1
    assert v.min_clearance_m >= failsafe_plan.scenario.constraints.min_clearance_m - 0.05
    plain = planner.plan(PAPER, max_wall_s=10.0)
    # The plain plan crashes with a stuck payload (the paper's 7th flight); the failsafe
    # plan pays for surviving it with a higher cost (eq. 15).
    assert plain.verification.failure_hits_terrain
    assert failsafe_plan.manoeuvre.cost > plain.manoeuvre.cost


def test_the_plan_carries_the_failsafe_trajectory(failsafe_plan):
    plan = schemas.Plan.model_validate(failsafe_plan.to_dict())
    assert plan.verification is not None and plan.verification.survives_release_failure
    assert plan.failsafe_trajectory is not None
    t_rel = plan.release.time_s
    before = [s for s in plan.failsafe_trajectory if s.t_s < t_rel - 1e-9]
    after = [s for s in plan.failsafe_trajectory if s.t_s > t_rel + 1e-9]
    assert {s.stage for s in before} == {"approach"} and {s.stage for s in after} == {"failsafe"}
    assert all(s.mass_kg == pytest.approx(3.87) for s in plan.failsafe_trajectory)
    times = [s.t_s for s in plan.failsafe_trajectory]
    assert np.allclose(np.diff(times)[:-1], plan.dt_s)
    assert times[: len(before)] == [s.t_s for s in plan.trajectory[: len(before)]]


def test_without_the_failsafe_the_problem_has_no_branch():
    for model, release in (("immediate", 0), ("pump", 3)):
        plain = DropProblem(ProblemShape(model, 4, release, 5, False))
        branch = DropProblem(ProblemShape(model, 4, release, 5, False, failsafe=True))
        assert "XF" not in plain.layout.blocks
        assert plain.key == f"drop_{model}_4_{release}_5_fixed"
        for name in ("failsafe_dynamics", "failsafe_clearance"):
            assert plain.g_slices[name].stop == plain.g_slices[name].start
            assert branch.g_slices[name].stop > branch.g_slices[name].start
        # The nominal part of g is the same rows in the same place.
        assert branch.g_slices["clearance"] == plain.g_slices["clearance"]


def test_no_survivable_plan_is_infeasible_with_the_largest_payload(planner: Planner):
    assert planner.plan(HEADWIND, max_wall_s=10.0).status == "optimal"  # without the failsafe
    # The payload bisection runs inside the deadline: 10 s for the plan, 30 s for it.
    result = planner.plan({**HEADWIND, "safety": FAILSAFE}, max_wall_s=40.0)
    assert result.status == "infeasible"
    assert "stuck payload" in result.reason
    # The option that made it infeasible is named, as the request spells it.
    assert "safety.failsafe" in result.reason
    found = re.search(r"largest payload for which one exists is ([0-9.]+) kg", result.reason)
    assert found, result.reason
    limit = float(found.group(1))
    assert 0.095 <= limit < 0.95
    at_limit = planner.plan(
        {**HEADWIND, "payload": {"mass_kg": limit}, "safety": FAILSAFE}, max_wall_s=10.0
    )
    assert at_limit.status == "optimal", at_limit.reason
    assert not at_limit.verification.failure_hits_terrain
