"""Warm-started re-planning: the same optimum as a cold solve, clean failures."""

import math

import numpy as np
import pytest
from planning_model import PLANNING_TRUTH

from planner import ScenarioError

REQUEST = {
    "payload": {"mass_kg": 0.85},
    "environment": {"wind": {"speed_mps": 3.0, "from_bearing_deg": 135.0}},
    # Re-flown in the plan's own model: the re-plans' verification checks their maths.
    "truth_model": PLANNING_TRUTH,
}


@pytest.fixture(scope="module")
def plan(planner):
    result = planner.plan(REQUEST).to_dict()
    assert result["status"] == "optimal"
    result["id"] = "plan-1"
    return result


def _state(plan, seconds):
    sample = min(plan["trajectory"], key=lambda s: abs(s["t_s"] - seconds))
    return {
        "position_m": sample["position_m"],
        "velocity_mps": sample["velocity_mps"],
        "pitch_rad": sample["pitch_rad"],
    }


@pytest.mark.parametrize("seconds", [0.1, 0.3, 0.5])
def test_warm_replan_finds_the_cold_optimum(planner, plan, seconds):
    state = _state(plan, seconds)
    warm = planner.replan(plan, {"state": state}).to_dict()
    cold = planner.replan(plan, {"state": state}, warm=False).to_dict()
    assert warm["status"] == cold["status"] == "optimal"
    assert warm["solver"]["warm_started"] is True and cold["solver"]["warm_started"] is False
    assert warm["cost"]["total"] == pytest.approx(cold["cost"]["total"], abs=1e-4)
    # Same manoeuvre: release point within centimetres.
    assert np.allclose(warm["release"]["position_m"], cold["release"]["position_m"], atol=0.05)
    assert warm["heading_deg"] == pytest.approx(plan["heading_deg"])
    assert warm["replanned_from"] == "plan-1"
    # The new plan starts where the vehicle is.
    assert np.allclose(warm["entry"]["position_m"], state["position_m"], atol=1e-6)
    assert warm["verification"]["miss_distance_m"] < 0.5


def test_replan_from_the_plan_keeps_to_it(planner, plan):
    # Bellman: from a state on the optimal path, the rest of the path stays optimal,
    # so the release is (nearly) where the plan had it.
    again = planner.replan(plan, {"state": _state(plan, 0.3)}).to_dict()
    assert np.allclose(again["release"]["position_m"], plan["release"]["position_m"], atol=0.3)


def test_replan_with_new_wind_changes_the_plan(planner, plan):
    stronger = {"speed_mps": 3.5, "from_bearing_deg": 135.0}
    again = planner.replan(plan, {"state": _state(plan, 0.3), "wind": stronger}).to_dict()
    assert again["status"] == "optimal"
    assert again["request"]["environment"]["wind"]["speed_mps"] == 3.5
    gap = math.dist(again["release"]["position_m"], plan["release"]["position_m"])
    assert gap > 0.05  # a stronger tailwind moves the release point


def test_replan_past_the_release_is_refused(planner, plan):
    after = plan["release"]["time_s"] + 0.2
    with pytest.raises(ScenarioError) as caught:
        planner.replan(plan, {"state": _state(plan, after)})
    assert caught.value.loc == "state.position_m"


def test_replan_of_a_plan_without_solution_is_refused(planner, plan):
    with pytest.raises(ScenarioError):
        planner.replan({**plan, "solution": None}, {"state": _state(plan, 0.2)})
    with pytest.raises(ScenarioError):
        planner.replan({**plan, "status": "infeasible"}, {"state": _state(plan, 0.2)})


def test_warm_start_from_a_wrong_plan_converges_or_fails_cleanly(planner, plan):
    rng = np.random.default_rng(7)
    solution = dict(plan["solution"])
    # Multipliers of another problem entirely, and a primal point shaken hard.
    solution["lam_g"] = list(rng.normal(0.0, 50.0, len(solution["lam_g"])))
    solution["lam_w"] = list(rng.normal(0.0, 50.0, len(solution["lam_w"])))
    solution["w"] = list(np.asarray(solution["w"]) * rng.uniform(0.5, 1.5, len(solution["w"])))
    wrong = {**plan, "solution": solution}
    state = _state(plan, 0.3)
    result = planner.replan(wrong, {"state": state}).to_dict()
    assert result["status"] in ("optimal", "infeasible", "solver_failed")
    if result["status"] == "optimal":
        cold = planner.replan(plan, {"state": state}, warm=False).to_dict()
        assert result["cost"]["total"] == pytest.approx(cold["cost"]["total"], abs=1e-3)
        assert result["verification"]["miss_distance_m"] < 0.5
    else:
        assert result["reason"]


def _replan_parts(planner, plan, seconds):
    from planner.model.scenario import Scenario, VehicleState
    from planner.ocp.values import scenario_values
    from planner.replan.previous import Previous, state_in_plane, time_along

    previous = Previous.of_plan(plan)
    old = previous.manoeuvre
    current = state_in_plane(VehicleState(**_state(plan, seconds)), old.heading_xy)
    t_now = time_along(previous, current)
    problem = planner.problem(old.shape)
    values = scenario_values(
        Scenario.from_dict(plan["request"]), heading_xy=old.heading_xy, start_state=current
    )
    return old, current, t_now, problem, values


@pytest.mark.parametrize("seconds", [0.1, 0.3, 0.5])
def test_the_shifted_guess_keeps_to_the_previous_plan(planner, plan, seconds):
    # The old controls, flown again from a state along the plan on the new (shorter)
    # grid, must arrive near the old release state: IPOPT then starts almost
    # feasible (flying each old control at its new node time drifted 0.4-2 m).
    from planner.replan.warm import shifted_guess

    old, current, t_now, problem, values = _replan_parts(planner, plan, seconds)
    guess = problem.layout.unpack(shifted_guess(problem, old, current, t_now, values))
    released = guess["X"][old.shape.approach]
    planned = old.states[old.release_node]
    assert math.hypot(released[0] - planned[0], released[2] - planned[2]) < 0.25


@pytest.mark.parametrize("seconds", [0.1, 0.3, 0.5])
def test_the_moved_multipliers_belong_to_the_guess(planner, plan, seconds):
    # A thrust the shifted guess holds at full must not start with a lower-bound
    # multiplier (CasADi's lam_x < 0): index-aligned duals gave exactly that.
    from planner.replan.previous import Previous
    from planner.replan.warm import multipliers, shifted_guess

    old, current, t_now, problem, values = _replan_parts(planner, plan, seconds)
    guess = problem.layout.unpack(shifted_guess(problem, old, current, t_now, values))
    lam_w, lam_g = multipliers(Previous.of_plan(plan), problem, old, t_now)
    z = problem.layout.unpack(lam_w)
    n = old.shape.approach
    # At a bound to IPOPT's tolerance: an interior point ends within about 1e-7 of it.
    at_full = guess["U"][:n, 1] >= 1.0 - 1e-6
    at_zero = guess["U"][:n, 1] <= 1e-6
    assert at_full.any() or at_zero.any()  # the plan does use its thrust limits
    assert np.all(z["U"][:n, 1][at_full] >= -1e-9)
    assert np.all(z["U"][:n, 1][at_zero] <= 1e-9)
    assert lam_g.shape == (problem.n_constraints,)


def test_the_moved_multipliers_save_iterations(planner, plan):
    # The same warm solves with the stored duals index-aligned take no fewer iterations.
    # (Under the thrust floor the pitch-over no longer sits on u's lower bound, whose
    # index-aligned multipliers cost the aligned start most: both take 3-4 here.)
    from planner.model.scenario import Scenario
    from planner.ocp.values import fixed_durations
    from planner.replan.previous import Previous
    from planner.replan.warm import multipliers, shifted_guess

    tau = fixed_durations(Scenario.from_dict(plan["request"]))
    moved = aligned = 0
    for seconds in (0.1, 0.3, 0.5):
        old, current, t_now, problem, values = _replan_parts(planner, plan, seconds)
        guess = shifted_guess(problem, old, current, t_now, values)
        stored = (
            np.asarray(plan["solution"]["lam_w"])[: problem.layout.size],
            np.asarray(plan["solution"]["lam_g"])[: problem.n_constraints],
        )
        runs = [
            problem.solve(values, guess, fixed_tau=tau, lam_w=w, lam_g=g, variant="warm")
            for w, g in (multipliers(Previous.of_plan(plan), problem, old, t_now), stored)
        ]
        assert all(raw.return_status == "Solve_Succeeded" for raw in runs)
        moved += runs[0].iterations
        aligned += runs[1].iterations
    assert moved <= aligned
