"""The plan's wall-time budget: the work after the search runs only when it fits.

The budget itself is checked on a fake clock (no timing in the assertions); the
planner's use of it with deadlines short enough that the extras cannot fit whatever
the machine's speed: 0.5 s leaves less than the conventional drop's 0.5 s, and 5000
samples take at least 1.5 s at the reference rate.
"""

from __future__ import annotations

from dataclasses import dataclass

import pytest
from hypothesis import given
from hypothesis import strategies as st

import schemas
from planner import Planner, outcome
from planner.compiled.budget import (
    MIN_SEARCH_S,
    RISK_FIXED_S,
    RISK_S_PER_SAMPLE,
    Budget,
    RiskCost,
    conventional_skip_reason,
    risk_skip_reason,
)

PAPER = {"payload": {"mass_kg": 0.85}, "constraints": {"heading_deg": 0.0}}
HEADWIND = {
    "payload": {"mass_kg": 0.95},
    "environment": {"wind": {"speed_mps": 8.2, "from_bearing_deg": 0.0}},
    "constraints": {"heading_deg": 0.0},
    "safety": {"failsafe": "stuck_payload"},
}
"""No stuck-payload-survivable plan exists (tests/planner/safety/test_failsafe.py)."""

seconds = st.floats(min_value=0.0, max_value=1e4, allow_nan=False)


@dataclass
class FakeClock:
    """A clock the test moves by hand."""

    now: float = 0.0

    def __call__(self) -> float:
        return self.now


@given(start=seconds, wall=seconds, elapsed=seconds, work=seconds)
def test_the_budget_is_what_is_left_of_the_deadline(start, wall, elapsed, work):
    clock = FakeClock(start)
    budget = Budget.starting(start, wall, clock)
    clock.now = start + elapsed
    assert budget.left_s() == pytest.approx(max(0.0, wall - elapsed), abs=1e-6)
    assert budget.left_s() >= 0.0
    if work + elapsed <= wall - 1e-6:
        assert budget.fits(work)
    if work + elapsed >= wall + 1e-6:
        assert not budget.fits(work)


@given(samples=st.integers(2, 5000), left=st.floats(0.0, 10.0))
def test_a_monte_carlo_runs_only_when_its_estimate_fits(samples, left):
    clock = FakeClock(100.0)
    budget = Budget(100.0 + left, clock)
    cost = RiskCost()
    reason = risk_skip_reason(budget, cost, samples)
    if cost.estimate_s(samples) <= left:
        assert reason is None
    else:
        assert reason is not None
        assert f"{samples} samples" in reason and "deadline_s" in reason


def test_the_monte_carlo_estimate_follows_the_recent_ones_measured():
    cost = RiskCost()
    first = cost.estimate_s(500)
    for _ in range(3):
        cost.observe(500, 4.0 * first)  # a loaded machine: four times slower
    assert cost.estimate_s(500) == pytest.approx(4.0 * first, rel=0.05)
    cost.observe(500, 0.0)  # one fast run among slow ones moves the median little
    assert cost.estimate_s(500) == pytest.approx(4.0 * first, rel=0.05)
    cost.observe(0, 100.0)  # no samples: nothing learnt
    assert cost.estimate_s(500) == pytest.approx(4.0 * first, rel=0.05)
    for _ in range(5):
        cost.observe(500, 0.0)  # never below half the reference machine's rate
    assert cost.per_sample_s == pytest.approx(RISK_S_PER_SAMPLE / 2.0)


def test_one_slow_first_run_cannot_make_the_next_plan_skip_its_risk():
    # A process's first Monte Carlo pays one-off costs; it once took 7 s per 500 samples.
    cost = RiskCost()
    cost.observe(60, 0.9)
    assert cost.estimate_s(500) <= RISK_FIXED_S + 500 * 5.0 * RISK_S_PER_SAMPLE + 1e-12
    assert cost.estimate_s(500) < 2.0


def test_the_conventional_drop_needs_a_search_s_worth_of_budget():
    clock = FakeClock(0.0)
    budget = Budget(MIN_SEARCH_S, clock)
    assert conventional_skip_reason(budget) is None
    clock.now = 1e-3
    reason = conventional_skip_reason(budget)
    assert reason is not None and "conventional.enabled" in reason


@pytest.fixture(scope="module")
def warm(planner: Planner) -> Planner:
    """The planner with the paper's shapes built, so a 0.5 s search finds its plan."""
    quiet = {**PAPER, "risk": {"samples": 0}, "conventional": {"enabled": False}}
    assert planner.plan(quiet, max_wall_s=10.0).status == "optimal"
    return planner


def test_a_short_deadline_plans_and_says_what_it_left_out(warm: Planner):
    result = warm.plan({**PAPER, "risk": {"samples": 5000}}, max_wall_s=0.5)
    assert result.status == "optimal", result.reason
    plan = schemas.Plan.model_validate(result.to_dict())
    assert plan.risk is None and plan.conventional is None
    parts = {o.part: o.reason for o in plan.omitted}
    assert set(parts) == {"risk", "conventional"}
    assert "5000 samples" in parts["risk"]
    assert "not planned" in parts["conventional"]


def test_a_plan_with_time_carries_everything(warm: Planner):
    result = warm.plan({**PAPER, "risk": {"samples": 50}}, max_wall_s=20.0)
    plan = schemas.Plan.model_validate(result.to_dict())
    assert plan.omitted == []
    assert plan.risk is not None and plan.risk.samples == 50
    assert plan.conventional is not None and plan.conventional.risk is not None


def test_a_failed_monte_carlo_says_so_in_the_plan(warm: Planner, monkeypatch):
    result = warm.plan({**PAPER, "risk": {"samples": 50}}, max_wall_s=10.0)
    result.risk, result.omitted = None, []

    def broken(_plan):
        raise FloatingPointError("/srv/secret/path: overflow")

    monkeypatch.setattr(outcome, "assess_scenario", broken)
    outcome.plan_risk(result, Budget(float("inf")), RiskCost())
    assert result.risk is None
    [omission] = result.omitted
    assert omission["part"] == "risk"
    assert "FloatingPointError" in omission["reason"]
    assert "/srv" not in omission["reason"]  # internals stay in the log


def test_no_time_left_for_the_payload_bisection_says_so(warm: Planner):
    result = warm.plan(HEADWIND, max_wall_s=0.5)
    assert result.status == "infeasible"
    assert "was not searched" in result.reason and "deadline_s" in result.reason


def test_a_bisection_out_of_time_does_not_blame_the_payload():
    from planner.model.scenario import Scenario
    from planner.safety.failsafe_limit import largest_payload

    scenario = Scenario.from_dict(HEADWIND)
    limit = largest_payload(scenario, lambda _lighter, _deadline: False, budget_s=0.0)
    assert limit.largest_kg is None and limit.out_of_time
    assert "deadline_s" in limit.words() and "not even" not in limit.words()
    limit = largest_payload(scenario, lambda _lighter, _deadline: False, budget_s=1e6)
    assert not limit.out_of_time and "not even" in limit.words()


class Unsolvable:
    """Stands in for the solver: every solve fails and takes ``solve_s`` of the fake clock."""

    def __init__(self, clock: FakeClock, solve_s: float) -> None:
        self.clock, self.solve_s, self.solves = clock, solve_s, 0

    def __call__(self, *_args, **_kwargs):
        self.solves += 1
        self.clock.now += self.solve_s
        return None


@given(solve_s=st.floats(0.01, 1.0), headings=st.integers(2, 72))
def test_a_walk_that_solves_nothing_stops_at_the_deadline_and_its_slack(solve_s, headings):
    from types import SimpleNamespace

    from planner.search import sweep as sweep_module

    clock = FakeClock(0.0)
    unsolvable = Unsolvable(clock, solve_s)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(sweep_module.time, "perf_counter", clock)
        patch.setattr(sweep_module, "first_success", unsolvable)
        patch.setattr(sweep_module, "accepted", lambda raw: raw)
        patch.setattr(sweep_module, "envelope_guess", lambda *_a: None)
        patch.setattr(sweep_module, "scenario_values", lambda *_a, **_k: None)
        patch.setattr(sweep_module, "fixed_durations", lambda _s: None)
        problems = SimpleNamespace(get=lambda *_a, **_k: None, build_s=0.0)
        walk = [(i, None) for i in range(headings)]
        deadline = 1.0
        sweep = sweep_module.HeadingSweep(problems, None)
        solved, _, _ = sweep.walk(None, None, [0.0] * headings, walk, {}, deadline)
    assert all(raw is None for raw in solved.values())
    # Every solve started before the deadline plus its slack, none after it.
    assert unsolvable.solves <= headings
    assert (unsolvable.solves - 1) * solve_s <= deadline + sweep_module.UNSOLVED_SLACK_S
    if unsolvable.solves < headings:
        assert clock.now > deadline + sweep_module.UNSOLVED_SLACK_S


@pytest.mark.parametrize("late", [False, True])
def test_a_search_out_of_time_tries_no_fallback_and_says_so(late, monkeypatch):
    from planner.compiled.budget import OUT_OF_TIME
    from planner.model.scenario import Scenario
    from planner.report.result import SolverFigures
    from planner.search import heading_search

    clock = FakeClock(5.0 if late else 0.5)
    fallbacks: list[float] = []
    monkeypatch.setattr(heading_search.time, "perf_counter", clock)
    monkeypatch.setattr(
        heading_search.HeadingSweep,
        "run",
        lambda self, s, headings, *a: ([None] * len(headings),) * 2,
    )
    monkeypatch.setattr(
        heading_search, "solve_fixed", lambda *a, **k: fallbacks.append(clock.now) or "tried"
    )
    from types import SimpleNamespace

    problems = SimpleNamespace(build_s=0.0, search_solvers=lambda _s: [], prepare=lambda _s: 0.0)
    search = heading_search.HeadingSearch(problems=problems, helper=None)
    figures = SolverFigures()
    scenario = Scenario.from_dict({"payload": {"mass_kg": 0.85}})
    attempts = search.search(scenario, figures, deadline=1.0)
    if late:
        assert attempts == [] and fallbacks == []
        assert figures.return_status == OUT_OF_TIME
    else:
        assert attempts == ["tried"] and fallbacks == [0.5]
        assert figures.return_status != OUT_OF_TIME


def test_a_search_out_of_time_is_a_solver_failure_not_an_infeasible_drop():
    import time as time_module

    from planner.compiled.budget import OUT_OF_TIME
    from planner.compiled.flights import Flights
    from planner.model.scenario import Scenario
    from planner.outcome import plan_result
    from planner.report.result import SolverFigures

    scenario = Scenario.from_dict({"payload": {"mass_kg": 0.85}})
    figures = SolverFigures(return_status=OUT_OF_TIME)
    result = plan_result(scenario, [], figures, time_module.perf_counter(), Flights())
    assert result.status == "solver_failed"
    assert "deadline_s" in result.reason
    lost = plan_result(scenario, [], SolverFigures(), 0.0, Flights())
    assert lost.status == "infeasible"


def test_a_failsafe_search_out_of_time_is_not_blamed_on_the_payload(warm: Planner, monkeypatch):
    from planner.compiled.budget import OUT_OF_TIME

    def out_of_time(_scenario, figures, _deadline, *_start):
        figures.return_status = OUT_OF_TIME
        return []

    monkeypatch.setattr(warm._search, "search", out_of_time)
    result = warm.plan(HEADWIND, max_wall_s=5.0)
    assert result.status == "solver_failed"
    assert "deadline_s" in result.reason and "stuck payload" not in result.reason


def test_building_a_problem_does_not_count_against_the_slack():
    """The service moves its kill on for each build, so the walk's slack does too."""
    from types import SimpleNamespace

    from planner.search.sweep import UNSOLVED_SLACK_S, past_slack

    clock = FakeClock(0.0)
    problems = SimpleNamespace(build_s=0.0)
    with pytest.MonkeyPatch.context() as patch:
        from planner.search import sweep as sweep_module

        patch.setattr(sweep_module.time, "perf_counter", clock)
        clock.now = 1.0 + UNSOLVED_SLACK_S + 0.1
        assert past_slack(problems, 0.0, deadline=1.0)
        problems.build_s = 3.0  # three seconds of it were a build
        assert not past_slack(problems, 0.0, deadline=1.0)
        assert past_slack(problems, 3.0, deadline=1.0)  # built before the plan began
