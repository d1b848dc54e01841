"""Every solve stops at the stop on the clock (planner.compiled.deadline), in this process
and in the helper's; without a stop the same solves converge."""

import math
import time

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from planner.compiled import deadline
from planner.compiled.deadline import STOPPED_AT_DEADLINE, solving_until
from planner.model.scenario import Scenario
from planner.ocp.values import scenario_values, shape_for
from planner.search.guess import envelope_guess

SMALL = {
    "payload": {"mass_kg": 0.85},
    "constraints": {"heading_deg": 20.0},
    "risk": {"samples": 0},
    "conventional": {"enabled": False},
    "nodes": {"approach": 8, "release": 2, "recovery": 8},
}
FREE = {**SMALL, "constraints": {}}


def _one_solve(planner):
    scenario = Scenario.from_dict(SMALL)
    problem = planner.problem(shape_for(scenario, scenario.nodes, heading_free=False))
    psi = math.radians(20.0)
    heading = (math.sin(psi), math.cos(psi))
    values = scenario_values(scenario, heading)
    return problem.solve(values, envelope_guess(problem, values, heading))


def test_a_solve_past_its_stop_ends_at_once_and_without_a_stop_it_converges(planner):
    free = _one_solve(planner)
    assert free.return_status != STOPPED_AT_DEADLINE and free.iterations > 3
    with solving_until(time.perf_counter()):
        stopped = _one_solve(planner)
    assert stopped.return_status == STOPPED_AT_DEADLINE
    assert stopped.iterations <= 1
    assert _one_solve(planner).return_status == free.return_status  # the stop is gone


def test_the_clock_is_read_at_the_first_iteration_and_then_every_few(planner, monkeypatch):
    looks = []
    original = deadline.StopAtDeadline.eval
    monkeypatch.setattr(
        deadline.StopAtDeadline, "eval", lambda self, arg: looks.append(1) or original(self, arg)
    )
    solved = _one_solve(planner)
    assert solved.iterations > 2 * deadline.CHECK_EVERY
    assert len(looks) == solved.iterations // deadline.CHECK_EVERY + 1


def test_a_plan_whose_solves_are_stopped_asks_for_a_longer_deadline_not_infeasible(planner):
    assert planner.plan(FREE).status == "optimal"
    for request in (SMALL, FREE):  # fixed heading, and the sweep with the helper's walks
        started = time.perf_counter()
        with solving_until(started):
            result = planner.plan(request, max_wall_s=30.0)
        assert result.status == "solver_failed", result.reason
        assert "deadline_s" in result.reason
        assert time.perf_counter() - started < 10.0  # not 30 s of walking the headings


def test_a_built_problem_moves_the_stop_on_by_its_build_time():
    with solving_until(100.0):
        deadline.extend_stop(2.5)
        assert deadline.current_stop() == 102.5
    assert deadline.current_stop() == math.inf


@given(st.lists(st.floats(0.0, 1e6), min_size=1, max_size=5))
def test_nested_stops_keep_the_earliest_and_restore_the_one_before(stops):
    def nest(rest, outer):
        if not rest:
            return
        with solving_until(rest[0]):
            assert deadline.current_stop() == min(outer, rest[0])
            nest(rest[1:], min(outer, rest[0]))
        assert deadline.current_stop() == outer

    nest(stops, math.inf)
    assert np.isinf(deadline.current_stop())
