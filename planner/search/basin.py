"""One basin of the heading sweep refined on the requested mesh, the heading free in a window.

The full mesh can hold a better family of dives than the sweep's, so each
promising sweep minimum is refined with the heading free. Continuation can
carry a poor family of dives along, so the starts are, in turn: the best of
the sweep point and its neighbours' second opinions (on the sweep mesh); the
envelope guess on the full mesh (the helper solves it meanwhile); and, when
the refinement went away from the vertex of the parabola through the sweep
point and its neighbours, the vertex itself. bench/HISTORY.md records what
each start decides.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from planner.compiled.problems import ProblemCache
from planner.compiled.solvers import CompiledProblem
from planner.model.environment import bearing_deg, unit_vector
from planner.model.scenario import Scenario
from planner.ocp.layout import RawSolution
from planner.ocp.parameters import OcpParameters
from planner.ocp.values import fixed_durations, scenario_values
from planner.report.result import SolverFigures
from planner.search.attempts import (
    ACCEPTED,
    Attempt,
    better,
    continue_from,
    first_success,
    neighbours,
)
from planner.search.fixed_heading import solve_fixed
from planner.search.guess import envelope_guess
from planner.search.heading import sweep_vertex, window
from planner.search.helper import SolveHelper
from planner.search.resample import resample
from planner.search.sweep import past_slack

FROM_SOLUTION = "from_solution"
"""The solver of :meth:`BasinRefinement.from_solution`
(:data:`planner.compiled.solver_options.FROM_SOLUTION_IPOPT`)."""


Inputs = tuple[CompiledProblem, OcpParameters[float], np.ndarray]
"""The problem, parameters and guess of a :meth:`BasinRefinement.from_solution` solve."""


@dataclass(frozen=True)
class Offer:
    """A :meth:`BasinRefinement.from_solution` solve handed to the helper ahead of time:
    of ``scenario`` from ``start`` with ``inputs``, its answer the helper's task ``ticket``."""

    scenario: Scenario
    start: RawSolution
    inputs: Inputs
    ticket: int


class BasinRefinement:
    """Refines sweep minima; see the module docstring."""

    def __init__(self, problems: ProblemCache, helper: SolveHelper | None) -> None:
        self._problems = problems
        self._helper = helper
        self.build_mark = 0.0  # problems.build_s when the plan began (HeadingSearch sets it)

    def refine(
        self,
        scenario: Scenario,
        headings: list[float],
        sweep: list[RawSolution | None],
        source: list[int | None],
        i: int,
        figures: SolverFigures,
        deadline: float,
    ) -> Attempt:
        """The basin of sweep point ``i`` (accepted), or the fixed heading from its best start."""
        sector = scenario.constraints.heading_sector_deg
        sweep_problem = self._problems.sweep(scenario)
        free = self._problems.requested(scenario, True)
        tau = fixed_durations(scenario)
        heading = unit_vector(headings[i])
        refine_values = scenario_values(scenario, window_deg=window(headings[i], sector))
        from_envelope = envelope_guess(free, refine_values, heading)
        handed = (
            self._helper is not None
            and time.perf_counter() < deadline
            and self._helper.submit(
                "solve",
                free.shape,
                False,
                refine_values,
                from_envelope,
                fixed_tau=tau,
                variant="opinion",
            )
        )
        best = self._second_opinions(scenario, headings, sweep, source, i, figures)
        guess = resample(best.parts, sweep_problem.shape, free, heading)
        raw = first_success(free, refine_values, [guess], figures, tau)
        other = self._helper.result() if handed and self._helper is not None else None
        # Past the deadline and its slack, no fallback solve: each may take IPOPT's 2 s,
        # and the fallbacks together would outlast the service's kill.
        late = past_slack(self._problems, self.build_mark, deadline)
        if (
            other is None
            and not late
            and (time.perf_counter() < deadline or raw.return_status not in ACCEPTED)
        ):
            other = free.solve(refine_values, from_envelope, fixed_tau=tau, variant="opinion")
        if other is not None:
            figures.count(other)
            raw = better(raw, other)
        costs = [r.cost if r is not None else None for r in sweep]
        vertex = sweep_vertex(headings, costs, i, sector is None)
        if (
            vertex is not None
            and time.perf_counter() < deadline
            and not towards(raw, headings[i], vertex)
        ):
            minimum = sweep[i]
            assert minimum is not None
            other = self._from_vertex(scenario, minimum, vertex, figures)
            raw = raw if other is None else better(raw, other)
        if raw.return_status in ACCEPTED or late:
            return Attempt(raw, None)
        return solve_fixed(self._problems, scenario, heading, figures, start=best)

    def _from_solution_inputs(
        self, scenario: Scenario, start: RawSolution, half_width_deg: float
    ) -> Inputs | None:
        """The problem, parameters and guess of :meth:`from_solution`'s solve (None: the
        start has no heading to centre on)."""
        free = self._problems.requested(scenario, True)
        centre = bearing_deg(*start.parts["heading"]) if "heading" in start.parts else None
        if centre is None:
            return None
        sector = scenario.constraints.heading_sector_deg
        values = scenario_values(scenario, window_deg=window(centre, sector, half_width_deg))
        return free, values, resample(start.parts, start.shape, free, unit_vector(centre))

    def offer_from_solution(
        self, scenario: Scenario, start: RawSolution, half_width_deg: float
    ) -> Offer | None:
        """Hand the helper :meth:`from_solution`'s solve now, so that it runs while this
        process goes on (the plan's risk, before its conventional drop is asked for); None
        when it was not handed (no helper, not warmed up, no heading to centre on)."""
        inputs = self._from_solution_inputs(scenario, start, half_width_deg)
        if inputs is None or self._helper is None:
            return None
        free, values, guess = inputs
        self._helper.prepare([(free.shape, False, FROM_SOLUTION)])
        handed = self._helper.submit(
            "solve",
            free.shape,
            False,
            values,
            guess,
            fixed_tau=fixed_durations(scenario),
            variant=FROM_SOLUTION,
        )
        return Offer(scenario, start, inputs, self._helper.ticket) if handed else None

    def from_solution(
        self,
        scenario: Scenario,
        start: RawSolution,
        figures: SolverFigures,
        half_width_deg: float,
        offer: Offer | None = None,
    ) -> Attempt | None:
        """One solve with the heading free within ``half_width_deg`` of ``start``'s heading,
        from ``start`` (another problem's solution of the same release model: the plan's,
        for its conventional drop); None when it is not accepted. The helper's answer to
        ``offer`` is taken when it was the same solve; else it is solved here."""
        raw = None
        if offer is not None and offer.start is start and offer.scenario == scenario:
            inputs: Inputs | None = offer.inputs  # the same solve: not resampled again
            raw = self._helper.result(offer.ticket) if self._helper is not None else None
        else:
            inputs = self._from_solution_inputs(scenario, start, half_width_deg)
        if inputs is None:
            return None
        free, values, guess = inputs
        if raw is None:
            # Its own solver (FROM_SOLUTION_IPOPT), built on the first such solve of a shape.
            self._problems.prepare([(free.shape, False, FROM_SOLUTION)])
            tau = fixed_durations(scenario)
            raw = free.solve(values, guess, fixed_tau=tau, variant=FROM_SOLUTION)
        figures.count(raw)
        return Attempt(raw, None) if raw.return_status in ACCEPTED else None

    def _second_opinions(
        self,
        scenario: Scenario,
        headings: list[float],
        sweep: list[RawSolution | None],
        source: list[int | None],
        i: int,
        figures: SolverFigures,
    ) -> RawSolution:
        """The sweep point's solution, or a cheaper one continued from a neighbour the
        sweep did not continue from (on the sweep mesh, at the point's heading)."""
        best = sweep[i]
        assert best is not None, "a basin is a solved sweep point"
        sweep_problem = self._problems.sweep(scenario)
        values = scenario_values(scenario, heading_xy=unit_vector(headings[i]))
        circular = scenario.constraints.heading_sector_deg is None
        tau = fixed_durations(scenario)
        for j in neighbours(i, len(headings), circular):
            neighbour = sweep[j]
            if j == source[i] or neighbour is None:
                continue
            other = sweep_problem.solve(values, neighbour.w, fixed_tau=tau)
            figures.count(other)
            if other.return_status in ACCEPTED and other.cost < best.cost:
                best = other
        return best

    def _from_vertex(
        self, scenario: Scenario, minimum: RawSolution, vertex: float, figures: SolverFigures
    ) -> RawSolution | None:
        """The sweep mesh at the vertex (continued from the sweep's minimum), refined in
        a window around the vertex if it beats the minimum there."""
        sweep_problem = self._problems.sweep(scenario)
        free = self._problems.requested(scenario, True)
        tau = fixed_durations(scenario)
        values = scenario_values(scenario, heading_xy=unit_vector(vertex))
        trial = continue_from(sweep_problem, values, minimum, figures, tau)
        if trial is None or trial.cost >= minimum.cost:
            return None
        sector = scenario.constraints.heading_sector_deg
        refine_values = scenario_values(scenario, window_deg=window(vertex, sector))
        guess = resample(trial.parts, sweep_problem.shape, free, unit_vector(vertex))
        raw = free.solve(refine_values, guess, fixed_tau=tau)
        figures.count(raw)
        return raw


def towards(raw: RawSolution, grid_deg: float, vertex_deg: float) -> bool:
    """Whether a refinement from the sweep's minimum at ``grid_deg`` went to the side
    of the parabola's vertex (then the vertex is in the basin it found)."""
    if raw.return_status not in ACCEPTED:
        return False
    moved = (bearing_deg(*raw.parts["heading"]) - grid_deg + 180.0) % 360.0 - 180.0
    predicted = (vertex_deg - grid_deg + 180.0) % 360.0 - 180.0
    return moved * predicted > 0.0
