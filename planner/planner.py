"""The planner: plan, re-plan and warm up, over compiled problems built once.

A :class:`Planner` owns the compiled problems of each shape it has met
(release model, node counts, heading mode; :mod:`planner.compiled.problems`)
and reuses them for every scenario; the heading search
(:mod:`planner.search.heading_search`, started from the library of solved
dives where it has an answer) finds the candidate plans and
:mod:`planner.outcome` makes the plan of them; :mod:`planner.safety` plans
the alternatives a request asks for, :mod:`planner.replan` re-plans. It is
not thread-safe (CasADi and IPOPT are not): give each worker process its own.

Requests arrive as ``schemas.PlanRequest`` and ``schemas.ReplanRequest``
(validated once, where they crossed into the process) or as the planner's own
:class:`~planner.model.scenario.Scenario` and
:class:`~planner.model.scenario.ReplanInputs`; a plain mapping is validated
as the schema's model on the way in (a file, a pipe). Plans go out as
:class:`~planner.report.result.PlanResult`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import replace
from functools import partial
from typing import TYPE_CHECKING, Any

import schemas
from planner.airspace.request import with_airspace
from planner.airspace.wind_profile import profile_kind
from planner.compiled.budget import (
    MIN_SEARCH_S,
    OUT_OF_TIME,
    Budget,
    RiskCost,
    conventional_skip_reason,
)
from planner.compiled.flights import Flights
from planner.compiled.problems import ProblemCache, request_shapes
from planner.compiled.solvers import CompiledProblem
from planner.library.dives import library_from_env
from planner.library.start import OPINION_VARIANT, LibrarySearch, start_variant
from planner.model.environment import unit_vector
from planner.model.errors import ScenarioError
from planner.model.feasibility import check_scenario
from planner.model.scenario import Nodes, ReplanInputs, Scenario, validated
from planner.ocp.layout import ProblemShape, RawSolution, SolverKey
from planner.ocp.values import fixed_durations, scenario_values
from planner.outcome import plan_result, plan_risk
from planner.replan.closed_loop import assess_replanning
from planner.replan.lean import LeanReplan
from planner.replan.previous import Previous, state_in_plane, time_along
from planner.replan.warm import resolve
from planner.report import dense_kernel
from planner.report.result import PlanResult, SolverFigures
from planner.report.verify import FAILURE_STEPS, verify
from planner.risk import compiled as compiled_monte_carlo
from planner.safety.conventional import conventional_scenario, envelope_refusal, plan_conventional
from planner.safety.failsafe_limit import LIMIT_BUDGET_S, largest_payload
from planner.safety.risk_bound import risk_bounded
from planner.search.attempts import ACCEPTED, Attempt
from planner.search.basin import FROM_SOLUTION, Offer
from planner.search.heading import Walk
from planner.search.heading_search import HeadingSearch
from planner.search.helper import SolveHelper
from planner.search.sweep import Solved, Sources
from planner.terrain.errors import SiteError
from planner.terrain.request import check_target_height, dem_target_height, scenario_in_enu
from planner.terrain.site import site_of

__all__ = ["ACCEPTED", "Planner"]

if TYPE_CHECKING:
    from planner.terrain.dem import Dem
    from planner.terrain.surface import Surface

PlanInput = schemas.PlanRequest | Scenario | Mapping[str, Any]
ReplanInput = schemas.ReplanRequest | ReplanInputs | Mapping[str, Any]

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
        (:mod:`planner.library.dives`): False never, True always (when the file is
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
        dives = library_from_env(library)
        self.library = None if dives is None else LibrarySearch(self.problems, dives, self._helper)
        """The search from the library of solved dives and its figures (None: off)."""
        self._search = HeadingSearch(self.problems, self._helper, self.library)
        self._risk_cost = RiskCost()  # measured by each Monte Carlo, for the next budget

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
        the seconds it took. That includes the conventional drop's one warm solve from the
        plan's solution (:meth:`BasinRefinement.from_solution`), which a default request
        asks for; not its heading search, the fallback when that solve fails."""
        started = time.perf_counter()
        nodes = nodes or Nodes()
        self.problems_for(nodes)
        # What the helper solves: the refinements and the sweep's walks.
        handed: list[SolverKey] = []
        for (shape, sweep), problem in self.problems.items():
            if shape.heading_free:
                handed.append((shape, sweep, "opinion"))
                if self.library is not None:
                    # The library's starts, solved on both processes; handed even when they
                    # are the cold solver, or a plan's prepare() sends the helper them again.
                    variant = start_variant(shape.release_model)
                    handed += [(shape, sweep, variant), (shape, sweep, OPINION_VARIANT)]
                    problem.variant(OPINION_VARIANT)
                    if variant is not None:
                        problem.variant(variant)
                continue
            if sweep:
                handed.append((shape, sweep, "warm"))
            else:
                problem.warm_solver  # noqa: B018 - built now, not on the first re-plan
            for intervals in (shape.intervals, shape.intervals + FAILURE_STEPS):
                self._flights.chain(shape.release_model, intervals)
        # The conventional drop's one solve (after the loop: none of the solvers above),
        # here and in the helper (:meth:`_offer` hands it that solve).
        conventional: list[SolverKey] = [
            (shape, False, FROM_SOLUTION)
            for shape, sweep in request_shapes(nodes, conventional=True)
            if shape.envelope and shape.heading_free and not sweep
        ]
        if self._helper is not None:
            self._helper.warm_up(handed + conventional)
        else:
            self.problems.prepare(handed)  # no helper: this process solves them itself
        self.problems.prepare(conventional)
        # The Monte Carlo's compiled loop: loaded from numba's cache (or compiled, the
        # first time on a machine), not on the first plan with risk.
        compiled_monte_carlo.warm_up()
        dense_kernel.warm_up()  # the dense trajectory's, which every plan's samples use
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

    def plan(
        self,
        request: PlanInput,
        max_wall_s: float = 5.0,
        dems: Mapping[str, Dem] | None = None,
    ) -> PlanResult:
        """Plan the drop of ``request``: a ``schemas.PlanRequest``, the planner's own
        :class:`Scenario`, or a mapping validated as ``schemas.PlanRequest``.

        ``dems`` holds the DEM that ``environment.terrain.dem_id`` names, by that id, read
        with :func:`planner.terrain.dem.read_dem` (the service's worker reads the stored
        file it is handed; a caller its own file). The planner never looks a DEM up itself.

        Raises
        ------
        ScenarioError
            When the request is malformed or the physics rules it out before solving.
        """
        started = time.perf_counter()
        scenario = with_airspace(_on_site(_scenario(request), dems or {}))
        offers: list[Offer] = []
        if scenario.safety.max_ground_contact_probability is not None:
            result = self._risk_bounded(scenario, started, max_wall_s)
        else:
            result = self._plan(
                scenario, started, max_wall_s, outcome=partial(self._offer, scenario, offers)
            )
        if result.status == "optimal" and scenario.conventional.enabled:
            # The plan's builds count here: the service waits deadline_s + grace + 1 s for a
            # plan's answer, and a conventional drop of new shapes builds four more solvers.
            budget = Budget.starting(started, max_wall_s)
            skipped = conventional_skip_reason(budget)
            if skipped is None:
                offer = offers[0] if offers else None
                result.conventional = self._conventional(scenario, budget, result, offer)
            else:
                result.omitted.append({"part": "conventional", "reason": skipped})
        return result

    def _offer(self, scenario: Scenario, offers: list[Offer], plan: PlanResult) -> None:
        """Hand the helper the conventional drop's solve from ``plan`` as soon as ``plan``
        is known, so that it runs while this process assesses the plan's risk."""
        if plan.status != "optimal" or plan.raw is None or not scenario.conventional.enabled:
            return
        conventional = conventional_scenario(scenario)
        if envelope_refusal(conventional) is None:
            offer = self._search.offer(conventional, plan.raw)
            offers += [offer] if offer is not None else []

    def _conventional(
        self, scenario: Scenario, budget: Budget, plan: PlanResult, offer: Offer | None = None
    ) -> PlanResult:
        """The conventional drop of the scenario (:mod:`planner.safety.conventional`): one
        solve from ``plan``'s solution, the heading free about its heading (the heading
        search only when that fails), in what is left of the plan's wall time (a service
        kills a plan past its deadline); the plan's own solver figures stay its own. That
        solve is the helper's answer to ``offer`` when it took it (:meth:`_offer`)."""

        def plan_once(conventional: Scenario) -> PlanResult:
            started = time.perf_counter()
            return self._plan(conventional, started, budget.left_s(), plan.raw, offer)

        return plan_conventional(scenario, plan_once)

    def _plan(
        self,
        scenario: Scenario,
        started: float,
        max_wall_s: float,
        start: RawSolution | None = None,
        offer: Offer | None = None,
        outcome: Callable[[PlanResult], None] | None = None,
    ) -> PlanResult:
        """One plan of the scenario as asked (the heading search, the outcome, its risk if
        the budget has room for it), from ``start`` (another plan's solution) when given,
        the first solve of which ``offer`` handed the helper (:meth:`HeadingSearch.search`);
        ``outcome`` is called with the plan before its risk is assessed."""
        check_scenario(scenario)
        figures = SolverFigures()
        built = self.problems.build_s
        attempts = self._search.search(scenario, figures, started + max_wall_s, start, offer)
        result = plan_result(scenario, attempts, figures, started, self._flights)
        if outcome is not None:
            outcome(result)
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

    def _risk_bounded(self, scenario: Scenario, started: float, max_wall_s: float) -> PlanResult:
        """The plan that meets ``safety.max_ground_contact_probability``
        (:mod:`planner.safety.risk_bound`), then its risk figures as the request asks."""
        quiet = replace(scenario, risk=replace(scenario.risk, samples=0, replan_hz=0.0))
        deadline = started + max_wall_s

        def plan_once(tightened: Scenario) -> PlanResult:
            budget = max(deadline - time.perf_counter(), MIN_ROUND_BUDGET_S)
            return self._plan(tightened, time.perf_counter(), budget)

        result = risk_bounded(quiet, plan_once, deadline)
        if result.manoeuvre is not None:
            # Reported as the real vehicle flies it: the request's clearance and thrust (so
            # the re-flight levels off on the whole usable thrust, as the Monte Carlo does).
            result.manoeuvre = result.manoeuvre.with_scenario(scenario)
            result.verification = verify(result.manoeuvre, self._flights)
            plan_risk(result, Budget(deadline), self._risk_cost)
            assess_replanning(self, result, Budget(deadline))
        # The request as asked: the backed-off clearance and thrust are the plan's own.
        result.scenario, result.request = scenario, scenario.to_request()
        result.solver.wall_ms = (time.perf_counter() - started) * 1e3
        return result

    def _failsafe_limit(self, result: PlanResult, budget: Budget) -> None:
        """No plan survives a stuck payload: say so, with the largest payload for which
        one does (:func:`planner.safety.failsafe_limit.largest_payload`) when what is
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
        previous: PlanResult | LeanReplan | Mapping[str, Any],
        request: ReplanInput,
        max_wall_s: float = 5.0,
        warm: bool = True,
        dems: Mapping[str, Dem] | None = None,
    ) -> PlanResult:
        """Re-plan from the vehicle's current state along ``previous``, keeping its heading.

        The MPC path: the previous solution, shifted to the current time, is the
        initial guess and its multipliers the dual start (``warm=False`` solves the
        same problem cold, from the shifted guess). ``previous`` is a plan of this
        process (or its :meth:`replan_lean`) or a stored plan (``schemas.Plan`` as
        JSON); ``request`` a ``schemas.ReplanRequest``, the planner's
        :class:`ReplanInputs` or a mapping validated as the former: the vehicle's ENU
        state, optionally the wind now and the new plan's risk settings (none unless
        asked: a re-plan must be fast), under the previous request's uncertainty. The
        new plan's time starts at the state. A stored plan over a DEM needs that DEM in
        ``dems`` under its id (as :meth:`plan`).

        Raises
        ------
        ScenarioError
            When ``previous`` is not an optimal plan with its solution, or the
            vehicle has passed the release point.
        """
        lean = self.replan_lean(previous, request, max_wall_s, warm, dems)
        result = lean.result()
        plan_risk(result, Budget(lean.started + max_wall_s), self._risk_cost)
        return result

    def replan_lean(
        self,
        previous: PlanResult | LeanReplan | Mapping[str, Any],
        request: ReplanInput,
        max_wall_s: float = 5.0,
        warm: bool = True,
        dems: Mapping[str, Dem] | None = None,
    ) -> LeanReplan:
        """:meth:`replan`'s solve, with what a flight loop reads of it and no more
        (:class:`~planner.replan.lean.LeanReplan`: ``flight_dict()`` for the loop,
        ``result()`` for :meth:`replan`'s whole answer, built when asked). No risk
        figures: :meth:`replan` adds those a request asks for. Raises as :meth:`replan`."""
        started = time.perf_counter()
        asked = _replan_inputs(request)
        mine = isinstance(previous, (PlanResult, LeanReplan))
        basis = Previous.of_result(previous) if mine else None  # type: ignore[arg-type]
        basis = basis or Previous.of_plan(previous)  # type: ignore[arg-type]
        old = basis.manoeuvre
        scenario = old.scenario if asked.wind is None else old.scenario.with_wind(asked.wind)
        heading_deg = basis.heading_deg
        scenario = replace(_along(scenario, heading_deg), risk=asked.risk)
        # A stored plan's scenario names its DEM by id: the caller hands the DEM, as to plan.
        scenario = with_airspace(_on_site(scenario, dems or {}))
        check_scenario(scenario)
        current = state_in_plane(asked.state, old.heading_xy)
        t_now = time_along(basis, current)
        figures = SolverFigures(warm_started=warm, headings_tried_deg=[heading_deg])
        values = scenario_values(scenario, heading_xy=old.heading_xy, start_state=current)
        tau = fixed_durations(scenario)
        deadline = started + max_wall_s
        # A measured wind (uniform) replaces a profile: the same layout, its own parameters.
        shape = replace(old.shape, wind_profile=profile_kind(scenario.environment.wind.profile))
        raw = resolve(self.problem(shape), basis, values, t_now, figures, warm, deadline, tau)
        attempt = Attempt(raw, old.heading_xy)
        return LeanReplan(scenario, attempt, figures, started, self._flights, basis.plan_id)


def _scenario(request: PlanInput) -> Scenario:
    """The scenario of a plan request (a mapping is validated first)."""
    if isinstance(request, Scenario):
        return request
    if isinstance(request, schemas.PlanRequest):
        return Scenario.from_request(request)
    return Scenario.from_dict(request)


def _on_site(scenario: Scenario, dems: Mapping[str, Dem]) -> Scenario:
    """The scenario on the DEM it names (``scenario.site``), or as it is on the plane, with
    a WGS84 start or a bearing from the target in ENU fields
    (:func:`planner.terrain.request.scenario_in_enu`).

    Raises
    ------
    ScenarioError
        When the request names a DEM the caller did not hand over, or one that does not
        cover its target or its manoeuvre, or a start that does not convert.
    """
    dem_id = scenario.environment.terrain.dem_id
    if dem_id is None or scenario.site is not None:
        return _in_enu(scenario, None if scenario.site is None else scenario.site.surface)
    if dem_id not in dems:
        raise ScenarioError(
            "environment.terrain.dem_id",
            f"names the DEM {dem_id}, which the planner was not given: read its file "
            "(planner.terrain.dem.read_dem) and pass it in dems under that id",
            dem_id,
        )
    try:
        site = site_of(scenario, dems[dem_id])
        if scenario.target is not None and scenario.target.alt_m is not None:
            check_target_height(scenario.target, site.surface)
        scenario = scenario_in_enu(scenario, site.surface)
        # The raw ground along a fixed heading is read once, here: a DEM short of the
        # manoeuvre is refused before any solve.
        if scenario.constraints.heading_deg is not None:
            site.line(unit_vector(scenario.constraints.heading_deg), scenario.start.distance_m)
    except SiteError as exc:
        raise ScenarioError(exc.loc, exc.message, exc.value, exc.limit) from None
    target = scenario.target
    if target is not None and target.alt_m is None:
        # target.alt_m null: the DEM gives the target's ground (the exports' AMSL heights).
        fields, _ = dem_target_height(target, site.surface)
        scenario = replace(scenario, target=replace(target, **fields))
    return replace(scenario, site=site)


def _in_enu(scenario: Scenario, surface: Surface | None) -> Scenario:
    """:func:`scenario_in_enu`, its refusal as a :class:`ScenarioError`."""
    try:
        return scenario_in_enu(scenario, surface)
    except SiteError as exc:
        raise ScenarioError(exc.loc, exc.message, exc.value, exc.limit) from None


def _replan_inputs(request: ReplanInput) -> ReplanInputs:
    """The inputs of a re-plan request (a mapping is validated first)."""
    if isinstance(request, ReplanInputs):
        return request
    if not isinstance(request, schemas.ReplanRequest):
        request = validated(schemas.ReplanRequest, request)
    return ReplanInputs.from_request(request)


def _along(scenario: Scenario, heading_deg: float) -> Scenario:
    """The scenario with its heading fixed at ``heading_deg`` (a re-plan keeps its plane)."""
    constraints = replace(scenario.constraints, heading_deg=heading_deg, heading_sector_deg=None)
    return replace(scenario, constraints=constraints)
