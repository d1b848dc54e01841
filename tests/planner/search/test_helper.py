"""The solver helper process: it changes when a plan is ready, never which plan."""

import logging
import time
from dataclasses import replace

import pytest

from planner import Planner
from planner.model.scenario import Scenario
from planner.ocp.values import scenario_values, shape_for
from planner.search.guess import envelope_guess
from planner.search.helper import SolveHelper

# Global heading (the search hands a solve to the helper), on a small mesh for speed.
SCENARIO = {
    "payload": {"mass_kg": 0.85},
    "environment": {
        "wind": {"speed_mps": 3.0, "from_bearing_deg": 120.0},
        "terrain": {"grade_percent": 20.0, "uphill_bearing_deg": 20.0},
    },
    "nodes": {"approach": 16, "release": 4, "recovery": 16},
}
WALL_S = 60.0
"""Which plan, not how fast: under load the 5 s default cut one search short (12.7 s)."""


def _figures(result):
    plan = result.to_dict()
    return plan["cost"]["total"], plan["heading_deg"], plan["release"]["position_m"]


@pytest.fixture(scope="module")
def alone():
    planner = Planner(helper=False)
    return planner.plan(SCENARIO, max_wall_s=WALL_S)


def test_the_helper_gives_the_plan_the_planner_finds_alone(alone, monkeypatch):
    helped = Planner(helper=True)
    taken: list[bool] = []
    submit = SolveHelper.submit

    def counted_submit(self, *args, **kwargs):
        taken.append(submit(self, *args, **kwargs))
        return taken[-1]

    monkeypatch.setattr(SolveHelper, "submit", counted_submit)
    try:
        _warmed_helper(helped)
        result = helped.plan(SCENARIO, max_wall_s=WALL_S)
        assert any(taken), "the helper was handed nothing"
        assert result.status == alone.status == "optimal"
        assert _figures(result) == _figures(alone)
        # The helper's solve is counted like the planner's own.
        assert result.solver.solves == alone.solver.solves
        assert result.solver.iterations == alone.solver.iterations
    finally:
        helped.close()


def _warmed_helper(planner: Planner) -> SolveHelper:
    """The planner's helper once it has built the scenario's search solvers (until then
    a plan hands it nothing)."""
    helper = planner._helper
    assert helper is not None
    helper.prepare(planner.problems.search_solvers(Scenario.from_dict(SCENARIO)))
    give_up = time.monotonic() + 300
    while not helper._warmed():
        assert time.monotonic() < give_up, "the helper did not warm up in 300 s"
        time.sleep(0.1)
    return helper


def test_a_helper_that_dies_mid_plan_is_replaced_and_the_plan_stands(alone, monkeypatch, caplog):
    helped = Planner(helper=True)
    helper = _warmed_helper(helped)
    submit = SolveHelper.submit

    killed = []

    def submit_then_die(self, *args, **kwargs):
        taken = submit(self, *args, **kwargs)
        if taken:  # dies holding the task
            self._process.kill()
            killed.append(self._process)
        return taken

    monkeypatch.setattr(SolveHelper, "submit", submit_then_die)
    try:
        with caplog.at_level(logging.WARNING, logger="firedrop.planner"):
            result = helped.plan(SCENARIO, max_wall_s=WALL_S)
        assert _figures(result) == _figures(alone)
        assert any("solver helper died" in r.getMessage() for r in caplog.records)
        assert killed, "the helper was handed nothing"
        # Dropped; a new one comes when the plan's next part (its conventional drop) asks.
        assert helper._process is None or helper._process not in killed
        monkeypatch.setattr(SolveHelper, "submit", submit)
        assert _figures(helped.plan(SCENARIO, max_wall_s=WALL_S)) == _figures(alone)
        assert helper._process is not None and helper._process.poll() is None
    finally:
        helped.close()


def test_a_solve_that_raises_in_the_helper_is_reported_and_the_helper_goes_on(caplog):
    scenario = Scenario.from_dict(SCENARIO)
    planner = Planner(helper=False)
    shape = shape_for(scenario, scenario.nodes, True)
    problem = planner.problem(shape)
    values = scenario_values(scenario, window_deg=(0.0, 90.0))
    guess = envelope_guess(problem, values, (0.0, 1.0))
    helper = SolveHelper({})
    try:
        with caplog.at_level(logging.WARNING, logger="firedrop.planner"):
            wrong = replace(values, release={"no_such_parameter": 1.0})
            assert helper.submit("solve", shape, False, wrong, guess)
            assert helper.result() is None
        assert any("no_such_parameter" in r.getMessage() for r in caplog.records)
        assert helper.submit("solve", shape, False, values, guess)
        raw = helper.result()
        mine = problem.solve(values, guess)
        assert raw is not None and raw.cost == pytest.approx(mine.cost, abs=1e-9)
    finally:
        helper.close()
    assert helper._process is None


def test_close_stops_the_helper_process():
    helped = Planner(helper=True)
    helped.plan(SCENARIO, max_wall_s=WALL_S)
    process = helped._helper._process
    assert process is not None and process.poll() is None
    helped.close()
    assert process.poll() is not None


def test_the_helper_dies_with_a_killed_planner_process():
    # A worker killed mid-plan (deadline, OOM) must not leave its helper behind.
    import signal
    import subprocess
    import sys
    import time

    script = (
        "from planner.search.helper import SolveHelper\n"
        "h = SolveHelper({}); h.warm_up([])\n"
        "print(h._process.pid, flush=True)\n"
        "import time; time.sleep(60)\n"
    )
    parent = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    try:
        helper_pid = int(parent.stdout.readline())
        time.sleep(1.0)  # the helper has imported the planner and asked for PDEATHSIG
        assert _alive(helper_pid)
        parent.send_signal(signal.SIGKILL)
        parent.wait()
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and _alive(helper_pid):
            time.sleep(0.05)
        if _alive(helper_pid):
            raise AssertionError(f"helper {helper_pid} outlived its killed parent")
    finally:
        parent.kill()


def _alive(pid: int) -> bool:
    """Running (a zombie nobody has reaped yet counts as dead)."""
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def test_a_helper_still_warming_up_is_not_waited_for():
    # Until its warm-up is done the helper declines tasks: the plan solves alone.
    import time

    scenario = Scenario.from_dict(SCENARIO)
    planner = Planner(helper=False)
    shape = shape_for(scenario, scenario.nodes, True)
    values = scenario_values(scenario, window_deg=(0.0, 90.0))
    guess = envelope_guess(planner.problem(shape), values, (0.0, 1.0))
    helper = SolveHelper({})
    try:
        helper.warm_up([(shape, False, "opinion")])
        assert not helper.submit("solve", shape, False, values, guess)  # still importing
        deadline = time.monotonic() + 60.0
        while not helper.submit("solve", shape, False, values, guess):
            assert time.monotonic() < deadline, "the helper never finished warming up"
            time.sleep(0.05)
        raw = helper.result()
        assert raw is not None
        assert raw.cost == pytest.approx(planner.problem(shape).solve(values, guess).cost, abs=1e-9)
    finally:
        helper.close()


def test_warm_ups_answered_together_are_all_counted():
    # Two warm-ups answered before the planner looks (a plan's prepare() while the first
    # was still building): one buffered read used to take both answers, select() never
    # saw the second, and the helper was never used again.
    import select

    helper = SolveHelper({})
    try:
        helper.warm_up([])
        helper.warm_up([])
        _, answers = helper._pipes()
        assert select.select([answers], [], [], 60.0)[0], "the helper never answered"
        time.sleep(1.0)  # the second answer is in the pipe beside the first
        deadline = time.monotonic() + 10.0
        while not helper._warmed():
            assert time.monotonic() < deadline, f"{helper._warming} warm-up(s) never counted"
            time.sleep(0.05)
    finally:
        helper.close()
