"""The re-plan's Newton path: IPOPT's answers, the fallback to IPOPT, only where it belongs.

Speed is measured in bench/replan/bench_replan.py, never here.
"""

import numpy as np
import pytest

from planner.compiled import newton
from planner.compiled.solver_options import SWEEP_VARIANTS
from planner.compiled.solvers import CompiledProblem, replan_solver_from_env
from planner.model.scenario import Scenario
from planner.ocp.values import fixed_durations, scenario_values
from planner.replan.previous import Previous

NODES = {"approach": 12, "release": 4, "recovery": 12}
RELEASES = {
    "immediate": {"model": "immediate"},
    "pump": {"model": "pump", "flow_kg_per_s": 2.0},
    "bucket": {"model": "bucket"},
}


def _request(model: str) -> dict:
    return {
        "payload": {"mass_kg": 0.85, "release": RELEASES[model]},
        "environment": {"wind": {"speed_mps": 3.0, "from_bearing_deg": 135.0}},
        "constraints": {"heading_deg": 20.0},
        "nodes": NODES,
        "risk": {"samples": 0},
    }


@pytest.fixture(scope="module")
def plans(planner):
    out = {}
    for model in RELEASES:
        plan = planner.plan(_request(model)).to_dict()
        assert plan["status"] == "optimal"
        out[model] = plan
    return out


def _state(plan, seconds):
    sample = min(plan["trajectory"], key=lambda s: abs(s["t_s"] - seconds))
    return {k: sample[k] for k in ("position_m", "velocity_mps", "pitch_rad")}


def _replan(planner, plan, solver, wind=None):
    problem = planner.problem(Previous.of_plan(plan).manoeuvre.shape)
    problem.replan_solver = solver
    try:
        return planner.replan(plan, {"state": _state(plan, 0.3), "wind": wind}).to_dict(), problem
    finally:
        problem.replan_solver = "ipopt"


@pytest.mark.parametrize("model", list(RELEASES))
@pytest.mark.parametrize("stronger", [False, True])
def test_the_newton_replan_gives_ipopts_answer(planner, plans, model, stronger):
    plan = plans[model]
    wind = {"speed_mps": 3.5, "from_bearing_deg": 135.0} if stronger else None
    baseline, _ = _replan(planner, plan, "ipopt", wind)
    fast, _ = _replan(planner, plan, "newton", wind)
    assert baseline["status"] == fast["status"] == "optimal"
    # Newton ends on the exact optimum, IPOPT at its tolerance (tol 1e-4, WARM_IPOPT):
    # the same cost to 1e-4; the release point of IPOPT's answer is only fixed to
    # about a millimetre (1.3 mm apart for the pump in the stronger wind) and its time to
    # about a millisecond (1.2 ms).
    assert fast["cost"]["total"] == pytest.approx(baseline["cost"]["total"], abs=1e-4)
    assert np.allclose(fast["release"]["position_m"], baseline["release"]["position_m"], atol=5e-3)
    assert fast["release"]["time_s"] == pytest.approx(baseline["release"]["time_s"], abs=2e-3)
    assert fast["verification"]["miss_distance_m"] < 0.5


def test_ipopt_solves_when_the_newton_steps_do_not_converge(planner, plans, monkeypatch):
    plan = plans["immediate"]
    baseline, problem = _replan(planner, plan, "ipopt")
    monkeypatch.setattr(newton, "MAX_STEPS", 0)  # no step: never converged
    tries, converged = problem.newton_tries, problem.newton_converged
    fallen_back, _ = _replan(planner, plan, "newton")
    assert problem.newton_tries == tries + 1 and problem.newton_converged == converged
    # IPOPT's warm solve from the same start: today's answer exactly.
    assert fallen_back["cost"]["total"] == baseline["cost"]["total"]
    assert fallen_back["solver"]["iterations"] == baseline["solver"]["iterations"]


def test_newton_converged_is_counted(planner, plans):
    _, problem = _replan(planner, plans["pump"], "ipopt")
    converged = problem.newton_converged
    _replan(planner, plans["pump"], "newton")
    assert problem.newton_converged == converged + 1


def test_the_sweeps_continuation_never_takes_the_newton_path(plans):
    # The sweep's warm solver continues 45 degrees from a neighbour: no warm start
    # for Newton, and its own IPOPT options must decide.
    shape = Previous.of_plan(plans["immediate"]).manoeuvre.shape
    sweep = CompiledProblem(shape, variants=SWEEP_VARIANTS)
    sweep.replan_solver = "newton"
    solution = plans["immediate"]["solution"]
    w = np.asarray(solution["w"])[: sweep.layout.size]
    lam_w = np.asarray(solution["lam_w"])[: sweep.layout.size]
    lam_g = np.asarray(solution["lam_g"])[: sweep.n_constraints]
    scenario = Scenario.from_dict(plans["immediate"]["request"])
    psi = np.radians(plans["immediate"]["heading_deg"])
    values = scenario_values(scenario, heading_xy=(float(np.sin(psi)), float(np.cos(psi))))
    tau = fixed_durations(scenario)
    sweep.solve(values, w, fixed_tau=tau, lam_w=lam_w, lam_g=lam_g, variant="warm")
    assert sweep.newton_tries == 0


def test_the_replan_solver_is_chosen_by_the_environment(monkeypatch):
    monkeypatch.delenv("FIREDROP_REPLAN_SOLVER", raising=False)
    assert replan_solver_from_env() == "ipopt"
    monkeypatch.setenv("FIREDROP_REPLAN_SOLVER", "Newton")
    assert replan_solver_from_env() == "newton"
    monkeypatch.setenv("FIREDROP_REPLAN_SOLVER", "sqp")
    with pytest.raises(ValueError, match="ipopt, newton"):
        replan_solver_from_env()
