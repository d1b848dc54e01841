"""The conventional drop from its plan's solution: one solve, the heading search's answer.

The planner solves the conventional drop (the envelope's OCP, eqs. 3-4 added to eqs.
15-18) once, the heading free within 90 degrees of its plan's, from the plan's solution,
instead of a second heading search. Here the same scenarios' conventional drops planned by
the full search (the library's starts, else the sweep) give the same cost J (eq. 15) and
heading: the wind and the slope choose one basin for both, though its best heading lies up
to 60 degrees from the aggressive plan's.
"""

import sys
import time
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


def _warmed_two_core_planner(request: dict) -> Planner:
    """A planner whose helper has built what a plan of ``request`` hands it (a cold
    helper builds beside its planner and declines tasks until it has)."""
    two_cores = Planner()
    two_cores.plan(request, max_wall_s=30.0)
    give_up = time.monotonic() + 300
    while not two_cores._helper._warmed():
        assert time.monotonic() < give_up, "the helper did not warm up in 300 s"
        time.sleep(0.1)
    return two_cores


def test_the_helper_solves_the_conventional_drop_while_the_plan_is_assessed(monkeypatch):
    # Planner._offer hands the helper the conventional drop's solve before the plan's
    # Monte Carlo; the answer is the one this process would have solved, bit for bit.
    from planner.search.helper import SolveHelper

    small = {"approach": 12, "release": 4, "recovery": 12}
    request = {**random_scenarios(1, "pump", 3)[0], "nodes": small, "risk": {"samples": 40}}
    answered = []
    result = SolveHelper.result

    def counting(self, ticket=None):
        answer = result(self, ticket)
        answered.append((ticket, answer is not None))
        return answer

    two_cores, one_core = _warmed_two_core_planner(request), Planner(helper=False)
    try:
        monkeypatch.setattr(SolveHelper, "result", counting)
        ours = two_cores.plan(request, max_wall_s=30.0)
    finally:
        two_cores.close()
    alone = one_core.plan(request, max_wall_s=30.0)
    assert ours.conventional is not None and alone.conventional is not None
    assert [taken for ticket, taken in answered if ticket is not None] == [True]
    assert ours.conventional.solver.solves == alone.conventional.solver.solves == 1
    assert ours.conventional.raw.cost == alone.conventional.raw.cost
    timed = ("wall_ms",)
    assert {k: v for k, v in ours.conventional.risk.items() if k not in timed} == {
        k: v for k, v in alone.conventional.risk.items() if k not in timed
    }
    assert ours.raw.cost == alone.raw.cost


def test_an_offer_overtaken_by_another_task_is_solved_here():
    # A task sent after the offer discards its answer: from_solution must not take the
    # later task's answer for its own, and solves the conventional drop itself.
    small = {"approach": 12, "release": 4, "recovery": 12}
    request = {**random_scenarios(1, "immediate", 3)[0], "nodes": small, "risk": {"samples": 0}}
    two_cores = _warmed_two_core_planner(request)
    try:
        plan = two_cores.plan({**request, "conventional": {"enabled": False}}, max_wall_s=30.0)
        scenario = conventional_scenario(Scenario.from_dict(request))
        offer = two_cores._search.offer(scenario, plan.raw)
        assert offer is not None
        other = two_cores._search.offer(scenario, plan.raw)  # the next task sent
        assert other is not None and other.ticket == offer.ticket + 1
        assert two_cores._helper.result(offer.ticket) is None
        again = two_cores.plan(request, max_wall_s=30.0)  # its own offer, answered
    finally:
        two_cores.close()
    alone = Planner(helper=False).plan(request, max_wall_s=30.0)
    assert again.conventional is not None and alone.conventional is not None
    assert again.conventional.raw.cost == alone.conventional.raw.cost
