"""The heading search: the best heading allowed, by a sweep and the refinement of its basins.

A fixed heading (or a sector of zero width) is one solve on the requested
mesh. Otherwise the sweep ranks the allowed headings on a coarse mesh, and
each local minimum within a margin of the best is refined with the heading
free (:mod:`planner.search.basin`), best first, while time is left. With a
library of solved dives (:mod:`planner.library.start`), a free heading
around the whole circle first refines the basins its near neighbours name, and
sweeps only when the library has no answer. Over a DEM (``scenario.site``) the
library does not apply and each basin is refined at fixed headings, each with its
corridor's ground profile (:mod:`planner.search.site_heading`): a corridor over a
ridge costs what flying over it costs, and a heading with no plan is no candidate.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Protocol

from planner.compiled.budget import OUT_OF_TIME
from planner.compiled.problems import ProblemCache
from planner.model.environment import bearing_deg, unit_vector
from planner.model.scenario import Scenario
from planner.ocp.layout import RawSolution, SolverKey
from planner.report.result import SolverFigures
from planner.search.attempts import Attempt
from planner.search.basin import BasinRefinement, Offer
from planner.search.fixed_heading import solve_fixed
from planner.search.heading import local_minima, sweep_candidates
from planner.search.helper import SolveHelper
from planner.search.site_heading import refine_on_site
from planner.search.sweep import HeadingSweep, past_slack

START_HALF_WIDTH_DEG = 90.0
"""The window about a given start's heading (:meth:`HeadingSearch.search`'s ``start``): the
conventional drop's best heading lies up to 60 degrees from its plan's
(tests/planner/safety/test_conventional_start.py)."""

SECOND_BASIN_MARGIN = 0.05
"""A second basin is refined only if its sweep cost is within this share (of |J|, at
least 0.5) of the best one's: far worse basins do not turn into the best on refinement."""


class ColdStart(Protocol):
    """Where a free heading's search may start instead of the sweep: the library of solved
    dives (:class:`planner.library.start.LibrarySearch`) is one."""

    def solvers(self, scenario: Scenario) -> list[SolverKey]:
        """The solvers :meth:`search` uses for ``scenario`` (built before it runs)."""
        ...

    def search(
        self, scenario: Scenario, figures: SolverFigures, deadline: float
    ) -> list[Attempt] | None:
        """The refined basins it found (best first), or None: then the sweep runs."""
        ...


class HeadingSearch:
    """Finds the candidate plans of one scenario; see the module docstring.

    ``start`` (the library of solved dives, or None) is tried first for a free heading
    around the whole circle; the sweep runs when it finds nothing.
    """

    def __init__(
        self,
        problems: ProblemCache,
        helper: SolveHelper | None,
        start: ColdStart | None = None,
    ) -> None:
        self._problems = problems
        self._helper = helper
        self.sweep = HeadingSweep(problems, helper)
        self._basins = BasinRefinement(problems, helper)
        self.start = start

    def _prepare(self, solvers: list[SolverKey]) -> float:
        """Build these solvers here and, meanwhile, in the helper; the seconds the builds
        here took, which the search adds to its deadline: building (once per shape) is not
        searching."""
        if self._helper is not None:
            self._helper.prepare(list(solvers))
        return self._problems.prepare(solvers)

    def offer(self, scenario: Scenario, start: RawSolution) -> Offer | None:
        """Hand the helper the solve that :meth:`search` of ``scenario`` from ``start``
        begins with, to run while this process goes on (pass the offer to that search);
        None when there is no such solve or it was not handed."""
        scenario = _sector_as_heading(scenario)
        if scenario.constraints.heading_deg is not None or scenario.ground_per_heading:
            return None
        return self._basins.offer_from_solution(scenario, start, START_HALF_WIDTH_DEG)

    def search(
        self,
        scenario: Scenario,
        figures: SolverFigures,
        deadline: float,
        start: RawSolution | None = None,
        offer: Offer | None = None,
    ) -> list[Attempt]:
        """The refined basins (or the one fixed-heading solve), best sweep cost first;
        with ``start`` (another plan's solution) a free heading is first solved once about
        its heading, before any search (by the helper, when ``offer`` handed it that)."""
        scenario = _sector_as_heading(scenario)
        c = scenario.constraints
        sector = c.heading_sector_deg
        if c.heading_deg is not None:
            figures.headings_tried_deg.append(c.heading_deg)
            # No ``start`` here: at a fixed heading the envelope guess costs as many
            # iterations as another plan's solution does, and keeps the answer as it was.
            return [solve_fixed(self._problems, scenario, unit_vector(c.heading_deg), figures)]

        circular = sector is None
        if start is not None and not scenario.ground_per_heading:
            # From another plan's solution (the conventional drop's, from its plan's): one
            # solve in a wide window about its heading; the search when it fails.
            warm = self._basins.from_solution(scenario, start, figures, START_HALF_WIDTH_DEG, offer)
            if warm is not None:
                figures.headings_tried_deg.append(bearing_deg(*warm.raw.parts["heading"]))
                return [warm]
        if circular and self.start is not None and not scenario.ground_per_heading:
            deadline += self._prepare(self.start.solvers(scenario))
            found = self.start.search(scenario, figures, deadline)
            if found:
                return found
        deadline += self._prepare(self._problems.search_solvers(scenario))
        # Problems built from here on do not count against the deadline's slack.
        self.sweep.build_mark = self._basins.build_mark = self._problems.build_s
        headings = sweep_candidates(scenario, sector)
        sweep, source = self.sweep.run(scenario, headings, circular, figures, deadline)
        costs = [raw.cost if raw else None for raw in sweep]
        candidates = local_minima(headings, costs, circular=circular)
        if not candidates:
            if past_slack(self._problems, self.sweep.build_mark, deadline):
                # Nothing solved and no time left: the requested mesh's fallback (up to
                # three solves of 2 s each) would overrun the service's kill.
                figures.return_status = OUT_OF_TIME
                return []
            return [
                solve_fixed(self._problems, scenario, unit_vector(h), figures) for h in headings[:1]
            ]
        attempts: list[Attempt] = []
        best_cost = costs[candidates[0]]
        assert best_cost is not None
        margin = max(SECOND_BASIN_MARGIN * abs(best_cost), 0.5)
        for i in candidates:
            cost = costs[i]
            if attempts and (
                time.perf_counter() > deadline or cost is None or cost > best_cost + margin
            ):
                break
            attempts.append(self._refine(scenario, headings, sweep, source, i, figures, deadline))
        return attempts

    def _refine(
        self,
        scenario: Scenario,
        headings: list[float],
        sweep: list[RawSolution | None],
        source: list[int | None],
        i: int,
        figures: SolverFigures,
        deadline: float,
    ) -> Attempt:
        """A basin's refinement: with the heading free (:mod:`planner.search.basin`) on the
        plane; over a DEM, whose ground depends on the heading, at fixed headings with
        their corridors' profiles (:mod:`planner.search.site_heading`)."""
        if not scenario.ground_per_heading:
            return self._basins.refine(scenario, headings, sweep, source, i, figures, deadline)
        return refine_on_site(self._problems, scenario, headings, sweep, i, figures, deadline)


def _sector_as_heading(scenario: Scenario) -> Scenario:
    """A sector of no width (or all 360 degrees from one edge) is its one heading."""
    c = scenario.constraints
    sector = c.heading_sector_deg
    if sector is not None and (sector[1] - sector[0]) % 360.0 == 0.0:
        c = replace(c, heading_deg=sector[0], heading_sector_deg=None)
        return replace(scenario, constraints=c)
    return scenario
