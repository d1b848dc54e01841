"""The planner: plan, re-plan and warm up, over compiled problems built once.

A :class:`Planner` owns the compiled problems of each shape it has met
(release model, node counts, heading mode; :mod:`planner.search.problems`)
and reuses them for every scenario; the heading search
(:mod:`planner.search.heading_search`) finds the candidate plans and
:mod:`planner.search.outcome` makes the plan of them. It is not thread-safe
(CasADi and IPOPT are not): give each worker process its own.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

from planner.compiled.solvers import CompiledProblem
from planner.model.feasibility import check_scenario
from planner.model.scenario import Nodes, Scenario, replan_inputs
from planner.ocp.layout import ProblemShape, RawSolution, SolverKey
from planner.report.result import PlanResult, SolverFigures
from planner.report.verify import FAILURE_STEPS, Flights
from planner.search.attempts import ACCEPTED, Attempt, first_success
from planner.search.budget import (
    MIN_SEARCH_S,
    OUT_OF_TIME,
    Budget,
    RiskCost,
    conventional_skip_reason,
)
from planner.search.conventional import plan_conventional
from planner.search.failsafe_limit import LIMIT_BUDGET_S, largest_payload
from planner.search.guess import envelope_guess
from planner.search.heading import Walk
from planner.search.heading_search import HeadingSearch
from planner.search.helper import SolveHelper
from planner.search.library import library_from_env
from planner.search.library_start import LibrarySearch, start_variant
from planner.search.outcome import plan_result, plan_risk, scenario_request
from planner.search.problems import ProblemCache
from planner.search.replan import (
    multipliers,
    previous_manoeuvre,
    shifted_guess,
    state_in_plane,
    time_along,
)
from planner.search.replan_loop import assess_replanning
from planner.search.risk_bound import risk_bounded
from planner.search.sweep import Solved, Sources
from planner.search.values import fixed_durations, scenario_values

__all__ = ["ACCEPTED", "Planner"]

MIN_ROUND_BUDGET_S = 1.0
"""A risk-bounded round's plan gets at least this, past the deadline if need be: a
round cut shorter finds no plan, and the rounds stop at the deadline anyway."""


class Planner:
    """Plans drops; holds the compiled problems (build once, solve many times).

    Parameters
    ----------
    ipopt
        Extra IPOPT options for every compiled problem.
    helper
        Hand one of the sweep's two walks and each basin's refinement from the
        envelope guess to a second process (:mod:`planner.search.helper`), so a plan
        uses two cores. The plans are the same either way.
    library
        Start a free heading's search from the library of solved dives
        (:mod:`planner.search.library`): False never, True always (when the file is
        there), None (the default) as ``FIREDROP_LIBRARY`` says (on when unset).
    """

    def __init__(
        self,
        ipopt: dict[str, Any] | None = None,
        helper: bool = True,
        library: bool | None = None,
    ) -> None:
        self._ipopt = ipopt or {}
        self.problems = ProblemCache(self._ipopt)
        self._flights = Flights()
        self._helper = SolveHelper(self._ipopt) if helper else None
        self._search = HeadingSearch(self.problems, self._helper, library_from_env(library))
        self._risk_cost = RiskCost()  # measured by each Monte Carlo, for the next budget

    @property
    def library(self) -> LibrarySearch | None:
        """The search from the library of solved dives and its figures (None: off)."""
        return self._search.library

    def close(self) -> None:
        """Stop the helper process (a plan after this starts a new one)."""
        if self._helper is not None:
            self._helper.close()

    def problem(self, shape: ProblemShape, sweep: bool = False) -> CompiledProblem:
        """The compiled problem of ``shape`` (see :class:`ProblemCache`)."""
        return self.problems.get(shape, sweep)

    @property
    def build_s(self) -> float:
        """Seconds spent building the problems compiled so far."""
        return self.problems.build_s

    def problems_for(self, nodes: Nodes) -> list[CompiledProblem]:
        """Every problem requests with these node counts use (built now if need be)."""
        return self.problems.for_nodes(nodes)

    def warm_up(self, nodes: Nodes | None = None) -> float:
        """Build every problem the default requests need, and the re-flights; returns
        the seconds it took."""
        started = time.perf_counter()
        self.problems_for(nodes or Nodes())
        # What the helper solves: the refinements and the sweep's walks.
        handed: list[SolverKey] = []
        for (shape, sweep), problem in self.problems.items():
            if shape.heading_free:
                handed.append((shape, sweep, "opinion"))
                if self.library is not None:
                    # The library's starts, solved on both processes; handed even when they
                    # are the cold solver, or a plan's prepare() sends the helper them again.
                    variant = start_variant(shape.release_model)
                    handed.append((shape, sweep, variant))
                    if variant is not None:
                        problem.variant(variant)
                continue
            if sweep:
                handed.append((shape, sweep, "warm"))
            else:
                problem.warm_solver  # noqa: B018 - built now, not on the first re-plan
            for intervals in (shape.intervals, shape.intervals + FAILURE_STEPS):
                self._flights.chain(shape.release_model, intervals)
        if self._helper is not None:
            self._helper.warm_up(handed)
        return time.perf_counter() - started

    def walk(
        self,
        scenario: Scenario,
        sweep_shape: ProblemShape,
        headings: list[float],
        walk: Walk,
        solved: Solved,
        deadline: float,
    ) -> tuple[Solved, Sources, SolverFigures]:
        """One walk of the heading sweep (what the helper process is handed)."""
        return self._search.sweep.walk(scenario, sweep_shape, headings, walk, solved, deadline)

    def plan(self, request: Mapping[str, Any] | Scenario, max_wall_s: float = 5.0) -> PlanResult:
        """Plan the drop of ``request`` (a ``schemas.PlanRequest`` dumped, or a Scenario).

        Raises
        ------
        ScenarioError
            When the request is malformed or the physics rules it out before solving.
        """
        started = time.perf_counter()
        if isinstance(request, Scenario):
            scenario, target = request, None
        else:
            scenario, target = Scenario.from_dict(request), request.get("target")
        if scenario.safety.max_ground_contact_probability is not None:
            result = self._risk_bounded(scenario, target, started, max_wall_s)
        else:
            result = self._plan(scenario, target, started, max_wall_s)
        if result.status == "optimal" and scenario.conventional.enabled:
            # The plan's builds count here: the service waits deadline_s + grace + 1 s for a
            # plan's answer, and a conventional drop of new shapes builds four more solvers.
            budget = Budget.starting(started, max_wall_s)
            skipped = conventional_skip_reason(budget)
            if skipped is None:
                result.conventional = self._conventional(scenario, target, budget)
            else:
                result.omitted.append({"part": "conventional", "reason": skipped})
        if not isinstance(request, Scenario):
            result.request["name"] = request.get("name")  # the operator's, carried through
        return result

    def _conventional(self, scenario: Scenario, target: Any, budget: Budget) -> PlanResult:
        """The conventional drop of the scenario (:mod:`planner.search.conventional`) in what
        is left of the plan's wall time (a service kills a plan past its deadline); the
        plan's own solver figures stay those of its own solves."""

        def plan_once(conventional: Scenario) -> PlanResult:
            return self._plan(conventional, target, time.perf_counter(), budget.left_s())

        return plan_conventional(scenario, target, plan_once)

    def _plan(
        self, scenario: Scenario, target: Any, started: float, max_wall_s: float
    ) -> PlanResult:
        """One plan of the scenario as asked (the heading search, the outcome, its risk if
        the budget has room for it)."""
        # The plan carries the request in full, defaults filled in.
        request_dict = scenario_request(scenario, target)
        check_scenario(scenario)
        figures = SolverFigures()
        built = self.problems.build_s
        attempts = self._search.search(scenario, figures, started + max_wall_s)
        result = plan_result(scenario, request_dict, attempts, figures, started, self._flights)
        # Building a problem of a new shape (seconds, once) is not the plan's time: a
        # fresh CLI process would otherwise spend its deadline there and omit the risk.
        budget = Budget.starting(started + (self.problems.build_s - built), max_wall_s)
        # A search that ran out of time says nothing about the payload: no bisection.
        out_of_time = result.solver.return_status == OUT_OF_TIME
        if scenario.safety.stuck_payload and result.status != "optimal" and not out_of_time:
            self._failsafe_limit(result, budget)
        plan_risk(result, budget, self._risk_cost)
        assess_replanning(self, result, budget)
        return result

    def _risk_bounded(
        self, scenario: Scenario, target: Any, started: float, max_wall_s: float
    ) -> PlanResult:
        """The plan that meets ``safety.max_ground_contact_probability``
        (:mod:`planner.search.risk_bound`), then its risk figures as the request asks."""
        quiet = replace(scenario, risk=replace(scenario.risk, samples=0, replan_hz=0.0))
        deadline = started + max_wall_s

        def plan_once(tightened: Scenario) -> PlanResult:
            budget = max(deadline - time.perf_counter(), MIN_ROUND_BUDGET_S)
            return self._plan(tightened, target, time.perf_counter(), budget)

        result = risk_bounded(quiet, plan_once, deadline)
        if result.manoeuvre is not None:
            # Reported as the real vehicle flies it: the request's clearance and thrust.
            result.manoeuvre = replace(result.manoeuvre, scenario=scenario)
            plan_risk(result, Budget(deadline), self._risk_cost)
            assess_replanning(self, result, Budget(deadline))
        # The request as asked: the backed-off clearance and thrust are the plan's own.
        result.scenario, result.request = scenario, scenario_request(scenario, target)
        result.solver.wall_ms = (time.perf_counter() - started) * 1e3
        return result

    def _failsafe_limit(self, result: PlanResult, budget: Budget) -> None:
        """No plan survives a stuck payload: say so, with the largest payload for which
        one does (:func:`planner.search.failsafe_limit.largest_payload`) when what is
        left of ``budget`` has room for the bisection."""
        figures = result.solver

        def survives(lighter: Scenario, deadline: float) -> bool:
            attempts = self._search.search(lighter, figures, deadline)
            return any(a.raw.return_status in ACCEPTED for a in attempts)

        started = time.perf_counter()
        if budget.fits(MIN_SEARCH_S):
            limit = largest_payload(
                result.scenario, survives, min(LIMIT_BUDGET_S, budget.left_s())
            ).words()
        else:
            limit = (
                f"the largest payload that has one was not searched: {budget.left_s():.2f} s "
                "of the deadline was left (give a longer deadline_s)"
            )
        result.status = "infeasible"
        result.reason = (
            f"no plan survives a stuck payload (safety.failsafe = stuck_payload): "
            f"{result.reason}; {limit}"
        )
        result.solver.wall_ms += (time.perf_counter() - started) * 1e3

    def replan(
        self,
        previous: Mapping[str, Any],
        state: Mapping[str, Any],
        wind: Mapping[str, Any] | None = None,
        max_wall_s: float = 5.0,
        warm: bool = True,
        risk: Mapping[str, Any] | None = None,
    ) -> PlanResult:
        """Re-plan from the vehicle's current state along ``previous``, keeping its heading.

        The MPC path: the previous solution, shifted to the current time, is the
        initial guess and its multipliers the dual start (``warm=False`` solves the
        same problem cold, from the shifted guess). ``state`` is a
        ``schemas.VehicleState`` dumped (ENU position, velocity, pitch); ``wind``
        optionally replaces the wind. The new plan's time starts at the state. ``risk``
        (``schemas.RiskSettings`` dumped) asks for the new plan's risk, under the previous
        request's uncertainty; without it a re-plan has none (it must be fast).

        Raises
        ------
        ScenarioError
            When ``previous`` is not an optimal plan with its solution, or the
            vehicle has passed the release point.
        """
        started = time.perf_counter()
        state, wind, settings = replan_inputs(state, wind, risk)  # as schemas.ReplanRequest
        old = previous_manoeuvre(previous)
        request = dict(previous["request"])
        asked = old.scenario  # the previous request's, parsed once
        if wind is not None:
            request["environment"] = {**request.get("environment", {}), "wind": dict(wind)}
            asked = Scenario.from_dict(request)
        heading_deg = float(previous["heading_deg"])
        scenario = replace(_along(asked, heading_deg), risk=settings)
        check_scenario(scenario)
        current = state_in_plane(state, old.heading_xy)
        t_now = time_along(old, current, previous["trajectory"])
        figures = SolverFigures(warm_started=warm, headings_tried_deg=[heading_deg])
        deadline = started + max_wall_s
        raw = self._resolve(previous, old, scenario, current, t_now, figures, warm, deadline)
        request_dict = scenario_request(scenario, request.get("target"))
        request_dict["name"] = request.get("name")  # the operator's, carried through
        attempts = [Attempt(raw, old.heading_xy)]
        result = plan_result(scenario, request_dict, attempts, figures, started, self._flights)
        plan_risk(result, Budget(deadline), self._risk_cost)
        result.replanned_from = previous.get("id")
        return result

    def _resolve(
        self, previous, old, scenario, current, t_now, figures, warm, deadline: float
    ) -> RawSolution:
        """The previous plan's problem from the current state: warm from the shifted
        solution and its multipliers, then cold from it, then from the envelope guess,
        each fallback only while ``deadline`` (``time.perf_counter()``) has not passed."""
        problem = self.problem(old.shape)
        values = scenario_values(scenario, heading_xy=old.heading_xy, start_state=current)
        guess = shifted_guess(problem, old, current, t_now, values)
        lam_w, lam_g = multipliers(previous["solution"], problem, old, t_now)
        tau = fixed_durations(scenario)
        raw = problem.solve(
            values,
            guess,
            fixed_tau=tau,
            lam_w=lam_w if warm else None,
            lam_g=lam_g if warm else None,
            variant="warm" if warm else None,
        )
        figures.count(raw)
        fallbacks = ([guess] if warm else []) + [None]  # None: the envelope guess.
        for fallback in fallbacks:
            if raw.return_status in ACCEPTED or time.perf_counter() >= deadline:
                break
            if fallback is None:
                fallback = envelope_guess(problem, values, old.heading_xy)
            raw = first_success(problem, values, [fallback], figures, tau)
        return raw


def _along(scenario: Scenario, heading_deg: float) -> Scenario:
    """The scenario with its heading fixed at ``heading_deg`` (a re-plan keeps its plane)."""
    constraints = replace(scenario.constraints, heading_deg=heading_deg, heading_sector_deg=None)
    return replace(scenario, constraints=constraints)
