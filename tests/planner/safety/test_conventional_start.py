"""The conventional drop from its plan's solution: one solve, the heading search's answer.

The planner solves the conventional drop (the envelope's OCP, eqs. 3-4 added to eqs.
15-18) once, the heading free within 90 degrees of its plan's, from the plan's solution,
instead of a second heading search. Here the same scenarios' conventional drops planned by
the full search (the library's starts, else the sweep) give the same cost J (eq. 15) and
heading: the wind and the slope choose one basin for both, though its best heading lies up
to 60 degrees from the aggressive plan's.
"""

import sys
from pathlib import Path

import pytest

from planner import Planner
from planner.model.scenario import Scenario
from planner.safety.conventional import conventional_scenario

sys.path.insert(0, str(Path(__file__).parents[3]))  # bench/ is the repository's, not installed
from bench.plans.scenarios import random_scenarios  # noqa: E402

COST_TOLERANCE = 1e-4
"""|J - J_search| <= this * max(1, |J_search|): both are IPOPT's optimum of one NLP to its
tolerance (1e-5 apart on the scenarios below)."""

CASES = [("immediate", 0), ("immediate", 1), ("pump", 2), ("bucket", 4)]
"""(release model, index) of bench/scenarios.random_scenarios(seed 3): the first two
conventional drops head 40 and 57 degrees from their plans'."""


def _arc(a: float, b: float) -> float:
    return abs((a - b + 180.0) % 360.0 - 180.0)


@pytest.mark.parametrize(("model", "index"), CASES)
def test_one_solve_from_the_plan_finds_the_searchs_conventional_drop(
    planner: Planner, model: str, index: int
):
    asked = random_scenarios(index + 1, model, 3)[index]
    request = {**asked, "risk": {"samples": 0}}
    plan = planner.plan(request, max_wall_s=30.0)
    assert plan.status == "optimal", plan.reason
    ours = plan.conventional
    assert ours is not None and ours.status == "optimal", plan.omitted
    searched = planner.plan(conventional_scenario(Scenario.from_dict(request)), max_wall_s=30.0)
    assert searched.status == "optimal", searched.reason
    assert ours.solver.solves == 1, "one solve, no search"
    assert searched.solver.solves > 1
    j = searched.raw.cost
    assert abs(ours.raw.cost - j) <= COST_TOLERANCE * max(1.0, abs(j))
    assert _arc(ours.manoeuvre.heading_deg, searched.manoeuvre.heading_deg) < 0.5


def test_a_stuck_payload_plans_branch_is_left_out_of_its_conventional_start(planner: Planner):
    # The plan carries the stuck-payload branch (safety.failsafe), its conventional drop
    # does not: the start drops the branch's blocks and is still the search's drop.
    asked = random_scenarios(1, "immediate", 3)[0]
    request = {**asked, "risk": {"samples": 0}, "safety": {"failsafe": "stuck_payload"}}
    plan = planner.plan(request, max_wall_s=30.0)
    assert plan.status == "optimal", plan.reason
    assert plan.raw.shape.failsafe and not plan.conventional.raw.shape.failsafe
    searched = planner.plan(conventional_scenario(Scenario.from_dict(request)), max_wall_s=30.0)
    assert plan.conventional.solver.solves == 1
    j = searched.raw.cost
    assert abs(plan.conventional.raw.cost - j) <= COST_TOLERANCE * max(1.0, abs(j))


def test_a_fixed_headings_conventional_drop_is_solved_as_before(planner: Planner):
    # At a fixed heading no start is handed on: the conventional drop is the very solve
    # of the scenario planned alone (the envelope guess), to the bit.
    asked = random_scenarios(1, "bucket", 5)[0]
    request = {**asked, "risk": {"samples": 0}}
    request["constraints"] = {**request["constraints"], "heading_deg": 30.0}
    plan = planner.plan(request, max_wall_s=30.0)
    assert plan.status == "optimal", plan.reason
    alone = planner.plan(conventional_scenario(Scenario.from_dict(request)), max_wall_s=30.0)
    assert plan.conventional.raw.cost == alone.raw.cost
    assert plan.conventional.solver.iterations == alone.solver.iterations


def test_the_warm_up_builds_the_conventional_drops_warm_solver():
    # Else a worker's first default plan of each model builds the envelope's problem and
    # its warm solver (about 0.3 s of both) after its own answer, inside the deadline.
    from planner.model.release import RELEASE_MODELS
    from planner.model.scenario import Nodes

    small = {"approach": 12, "release": 4, "recovery": 12}
    planner = Planner(helper=False)
    planner.warm_up(Nodes(**small))
    built, problems = planner.build_s, len(planner.problems)
    for model in RELEASE_MODELS:
        request = {"payload": {"mass_kg": 0.85, "release": {"model": model}}, "nodes": small}
        plan = planner.plan({**request, "risk": {"samples": 0}}, max_wall_s=30.0)
        assert plan.status == "optimal", plan.reason
        assert plan.conventional is not None and plan.conventional.status == "optimal"
        assert plan.conventional.solver.solves == 1, "the warm solve, not the search"
    assert len(planner.problems) == problems
    assert planner.build_s == built
