"""The heading sweep: the fixed-heading problem at each candidate heading, on a coarse mesh.

From the start heading two walks go each way; each heading starts from its
neighbour's solution, primal and dual (continuation), and falls back to the
envelope guess for its heading. The helper process takes one of the walks.
"""

from __future__ import annotations

import time

from planner.compiled.problems import ProblemCache
from planner.model.environment import unit_vector
from planner.model.scenario import Scenario
from planner.ocp.layout import ProblemShape, RawSolution
from planner.ocp.values import fixed_durations, scenario_values
from planner.report.result import SolverFigures
from planner.search.attempts import accepted, continue_from, first_success, neighbours
from planner.search.guess import envelope_guess
from planner.search.heading import Walk, sweep_walk
from planner.search.helper import SolveHelper

Solved = dict[int, RawSolution | None]
Sources = dict[int, int | None]

UNSOLVED_SLACK_S = 0.5
"""A walk with nothing solved yet goes on past the deadline (a plan a little late beats
none), but at most this long: an infeasible scenario solves no heading, and walking every
one would run past the service's kill at the deadline plus its grace."""


def past_slack(problems: ProblemCache, build_mark: float, deadline: float) -> bool:
    """Whether ``deadline`` and :data:`UNSOLVED_SLACK_S` have passed on the clock of solving:
    the problems built since ``build_mark`` (``problems.build_s`` when the plan began) do
    not count, as the service moves its kill on for each build."""
    solving = time.perf_counter() - (problems.build_s - build_mark)
    return solving > deadline + UNSOLVED_SLACK_S


class HeadingSweep:
    """Solves the sweep headings of one scenario; see the module docstring."""

    def __init__(self, problems: ProblemCache, helper: SolveHelper | None) -> None:
        self._problems = problems
        self._helper = helper
        self.build_mark = 0.0  # problems.build_s when the plan began (HeadingSearch sets it)

    def run(
        self,
        scenario: Scenario,
        headings: list[float],
        circular: bool,
        figures: SolverFigures,
        deadline: float,
    ) -> tuple[list[RawSolution | None], list[int | None]]:
        """Solve at each of ``headings``; a heading still unsolved after the walks gets
        its other neighbour's solution. Returns the solutions (None where none was
        found) and the index each one continued from (None: the envelope guess)."""
        count = len(headings)
        sweep: list[RawSolution | None] = [None] * count
        source: list[int | None] = [None] * count
        start, ahead, back = sweep_walk(scenario, headings, circular)
        shape = self._problems.sweep(scenario).shape
        first = self.walk(scenario, shape, headings, [(start, None)], {}, deadline)
        # The two walks away from the start are independent: the helper takes one.
        handed = (
            self._helper is not None
            and bool(back)
            and time.perf_counter() < deadline
            and self._helper.submit("walk", scenario, shape, headings, back, first[0], deadline)
        )
        walks = [first, self.walk(scenario, shape, headings, ahead, first[0], deadline)]
        helped = self._helper.result() if handed and self._helper is not None else None
        walks.append(helped or self.walk(scenario, shape, headings, back, first[0], deadline))
        for solved, sources, spent in walks:
            for i, raw in solved.items():
                sweep[i], source[i] = raw, sources[i]
            figures.absorb(spent)
        self._fill_gaps(
            scenario,
            headings,
            circular,
            [(start, None), *ahead, *back],
            sweep,
            source,
            figures,
            deadline,
        )
        return sweep, source

    def _fill_gaps(
        self,
        scenario: Scenario,
        headings: list[float],
        circular: bool,
        walk: Walk,
        sweep: list[RawSolution | None],
        source: list[int | None],
        figures: SolverFigures,
        deadline: float,
    ) -> None:
        """Continue each unsolved heading from the neighbour the walk did not come from."""
        problem = self._problems.sweep(scenario)
        tau = fixed_durations(scenario)
        for i, j in reversed(walk):
            others = [k for k in neighbours(i, len(headings), circular) if k != j]
            if sweep[i] is not None or not others or sweep[others[0]] is None:
                continue
            if time.perf_counter() > deadline:
                break
            values = scenario_values(scenario, heading_xy=unit_vector(headings[i]))
            neighbour = sweep[others[0]]
            assert neighbour is not None
            sweep[i] = continue_from(problem, values, neighbour, figures, tau)
            source[i] = others[0] if sweep[i] is not None else None

    def walk(
        self,
        scenario: Scenario,
        sweep_shape: ProblemShape,
        headings: list[float],
        walk: Walk,
        solved: Solved,
        deadline: float,
    ) -> tuple[Solved, Sources, SolverFigures]:
        """Solve the sweep headings of ``walk`` in order (``heading.sweep_walk``).

        Each starts from its neighbour's solution (``solved`` holds those from
        before the walk) and falls back to the envelope guess for its heading.
        Returns the walk's solutions (None where none was found), the index each
        continued from (None: the envelope guess) and the solver figures.
        """
        problem = self._problems.get(sweep_shape, sweep=True)
        tau = fixed_durations(scenario)
        figures = SolverFigures()
        solved = dict(solved)
        sources: Sources = {}
        for i, j in walk:
            if time.perf_counter() > deadline and (
                any(solved.values()) or past_slack(self._problems, self.build_mark, deadline)
            ):
                break
            values = scenario_values(scenario, heading_xy=unit_vector(headings[i]))
            raw, sources[i] = None, None
            neighbour = solved.get(j) if j is not None else None
            if neighbour is not None:
                raw = continue_from(problem, values, neighbour, figures, tau)
                sources[i] = j if raw is not None else None
            if raw is None:
                guess = envelope_guess(problem, values, unit_vector(headings[i]))
                raw = accepted(first_success(problem, values, [guess], figures, tau))
            solved[i] = raw
            figures.headings_tried_deg.append(headings[i])
        return {i: solved[i] for i in sources}, sources, figures
