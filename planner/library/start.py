"""A cold plan from the library of solved dives: a few refinements instead of a sweep.

The nearest library scenarios (:mod:`planner.library.dives`) name the heading
basins to refine and give each one its initial guess: the neighbour's own
solution on the requested mesh, its start moved onto the query's. Each basin
is refined as the sweep's basins are (:mod:`planner.search.basin`): the heading
free inside a window around the basin's heading; a start at an earlier start's
heading is not refined again. The answer stands only if it is IPOPT's success (or
its acceptable level) and its heading stayed inside its window; otherwise, or when
no library scenario is near, the search sweeps.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass, field, replace
from functools import partial

import numpy as np

from planner.compiled.problems import ProblemCache
from planner.compiled.solvers import CompiledProblem
from planner.library.dives import DiveLibrary, Frame, SubLibrary, scenario_features
from planner.model.environment import bearing_deg, unit_vector
from planner.model.feasibility import heading_problem
from planner.model.scenario import Scenario
from planner.ocp.layout import RawSolution, SolverKey
from planner.ocp.parameters import OcpParameters
from planner.ocp.values import fixed_durations, scenario_values, shape_for
from planner.report.result import SolverFigures
from planner.search.attempts import ACCEPTED, Attempt
from planner.search.guess import envelope_guess
from planner.search.heading import window
from planner.search.helper import SolveHelper

NEIGHBOURS = 4
"""Library scenarios consulted per query."""

NEAR_DISTANCE = 1.0
"""A library scenario farther than this (normalised features) from the query is no
neighbour; with none nearer the search sweeps. Inside the library's ranges every query
has a neighbour nearer than this (bench/README.md); a neighbour that far still names the
right basin, its guess being a dive of the same kind."""

CLOSE_BASIN_SHARE = 0.02
"""A neighbour's other basin is refined too when its cost is within this share of |J| of
the neighbour's best: near the edge of a basin's region the two trade places."""

MAX_CANDIDATES = 3
"""Basins refined from neighbours' solutions per plan; with the envelope guess's second
opinion (on the helper process) a plan is at most four solves; fewer candidates left
more unseen scenarios worse than the full search (bench/README.md, "Cold starts")."""

ENVELOPE_OPINION = True
"""Refine the first basin's window from the envelope guess too (bench/README.md)."""

OPINION_VARIANT = "library_opinion"
"""The opinion's solver: the sweep's second opinion given up sooner
(:data:`planner.compiled.solver_options.LIBRARY_OPINION_IPOPT`)."""

SAME_BASIN_DEG = 5.0
"""A start whose heading lies this close to an earlier start's is not refined: in its
window the earlier one's refinement reaches the same basin (on the 600 unseen
scenarios of bench/README.md, "Fewer solves a library plan", dropping them changed no
plan's pass of the gate up to 6 degrees; 7 left one more plan 1.4 % worse)."""

WINDOW_DEG = 35.0
"""Half the width of a library start's heading window, narrower than the sweep's
(WINDOW_HALF_WIDTH_DEG, 50), so that each neighbour's basin is refined in its own window:
in 50 a start from the best basin can slide into a neighbouring local optimum (bench/README.md,
"Each basin in its own window")."""

EDGE_MARGIN_DEG = 3.0
"""A refinement whose heading ends this close to its window's edge found no minimum
inside the window: the library's basin was wrong, so the search sweeps."""

START_VARIANTS: dict[str, str | None] = {"immediate": "library", "pump": None, "bucket": None}
"""The solver of the starts from neighbours' solutions, by release model: a monotone
barrier from mu 1e-2 (:data:`planner.compiled.solver_options.LIBRARY_IPOPT`), or the cold
solver (None, an adaptive barrier). The monotone one is faster and as good for the
immediate release; for the gradual ones it left more unseen plans short of the full
search (bench/README.md, "Cold starts")."""


def start_variant(release_model: str) -> str | None:
    """The solver of a release model's starts from neighbours (:data:`START_VARIANTS`)."""
    return START_VARIANTS.get(release_model)


FLYABLE_SHIFT_DEG = 15
"""How far a candidate heading the start cannot fly from is moved to a flyable one."""


@dataclass(frozen=True)
class Candidate:
    """A basin to refine: its heading, the guess's blocks and the neighbour's distance."""

    heading_deg: float
    guess: np.ndarray
    distance: float


@dataclass(frozen=True)
class Job:
    """One refinement to solve: its values (the window), guess, solver and window centre."""

    values: OcpParameters[float]
    guess: np.ndarray
    variant: str | None
    center_deg: float


@dataclass
class LibraryFigures:
    """What the library did over a planner's plans (bench/)."""

    queries: int = 0
    hits: int = 0
    fallbacks: Counter[str] = field(default_factory=Counter)  # by reason

    def miss(self, reason: str) -> None:
        self.fallbacks[reason] += 1


def candidates(sub: SubLibrary, features: np.ndarray, frame: Frame) -> list[Candidate]:
    """The basins the near neighbours refined, nearest neighbour first: each one's best and
    those within :data:`CLOSE_BASIN_SHARE` of its best. A second neighbour's best basin
    counts even at the first one's heading (its solution can be another family of dives,
    bench/README.md "Cold starts"); :func:`distinct` then drops the starts that repeat a
    heading, which on the unseen scenarios the opinion's family covers ("Fewer solves a
    library plan")."""
    out: list[Candidate] = []
    for neighbour in sub.nearest(features, NEIGHBOURS):
        if neighbour.distance > NEAR_DISTANCE or not neighbour.basins:
            continue
        best = neighbour.basins[0].cost
        for basin in neighbour.basins:
            if basin.cost - best > CLOSE_BASIN_SHARE * abs(best):
                break  # the basins are best first
            heading = frame.absolute(basin.uphill_rel_deg, basin.wind_rel_deg)
            out.append(Candidate(heading, basin.guess, neighbour.distance))
    return out[:MAX_CANDIDATES]


def _apart(a_deg: float, b_deg: float) -> float:
    return abs((a_deg - b_deg + 180.0) % 360.0 - 180.0)


def _in_window(job: Job, raw: RawSolution | None) -> bool:
    """Whether ``raw`` is an accepted solve that ended inside ``job``'s own window."""
    if raw is None or raw.return_status not in ACCEPTED:
        return False
    found = bearing_deg(*raw.parts["heading"])
    return _apart(found, job.center_deg) <= WINDOW_DEG - EDGE_MARGIN_DEG


def distinct(starts: list[Candidate]) -> list[Candidate]:
    """``starts`` in their order without those within :data:`SAME_BASIN_DEG` of an earlier
    one's heading (after :func:`_flyable` moved them)."""
    kept: list[Candidate] = []
    for start in starts:
        if all(_apart(start.heading_deg, k.heading_deg) >= SAME_BASIN_DEG for k in kept):
            kept.append(start)
    return kept


def _flyable(scenario: Scenario, candidate: Candidate) -> Candidate | None:
    """``candidate`` at its heading, or at the nearest heading within
    :data:`FLYABLE_SHIFT_DEG` the start can fly (above the terrain, the crosswind within
    the thrust); None when there is none."""
    for shift in range(FLYABLE_SHIFT_DEG + 1):
        for signed in (shift, -shift) if shift else (0,):
            heading = (candidate.heading_deg + signed) % 360.0
            if heading_problem(scenario, heading) is None:
                return replace(candidate, heading_deg=heading)
    return None


class LibrarySearch:
    """The heading search from the library; see the module docstring."""

    def __init__(
        self, problems: ProblemCache, library: DiveLibrary, helper: SolveHelper | None = None
    ) -> None:
        self._problems = problems
        self._helper = helper
        self.library = library
        self.figures = LibraryFigures()

    def solvers(self, scenario: Scenario) -> list[SolverKey]:
        """The (shape, sweep, variant) solvers the starts of ``scenario`` use: the requested
        heading-free problem's starts from neighbours and its envelope guess's opinion;
        none when the library does not describe ``scenario``."""
        sub = self.library.part(scenario)
        if sub is None or sub.mismatch(scenario) is not None:
            return []
        free = shape_for(scenario, scenario.nodes, True)
        return [(free, False, start_variant(free.release_model)), (free, False, OPINION_VARIANT)]

    def search(
        self, scenario: Scenario, figures: SolverFigures, deadline: float
    ) -> list[Attempt] | None:
        """The refined basins the library names, or None (then the search sweeps)."""
        self.figures.queries += 1
        sub = self.library.part(scenario)
        why = "no library for this release model" if sub is None else sub.mismatch(scenario)
        if sub is None or why is not None:
            self.figures.miss(why.split(" ")[0] if why else "none")
            return None
        features, frame = scenario_features(scenario)
        starts = distinct(
            [
                c
                for c in map(partial(_flyable, scenario), candidates(sub, features, frame))
                if c is not None
            ]
        )
        if not starts:
            self.figures.miss("no neighbour near")
            return None
        attempts = self._refine_all(scenario, starts, figures, deadline)
        if not attempts:
            self.figures.miss("refinement not accepted")
            return None
        self.figures.hits += 1
        return attempts

    def _refine_all(
        self, scenario: Scenario, starts: list[Candidate], figures: SolverFigures, deadline: float
    ) -> list[Attempt]:
        """Each candidate refined from its neighbour's solution, and the first one's window
        from the envelope guess too (:meth:`_solve_jobs`): a neighbour can carry a poorer
        family of dives."""
        free = self._problems.requested(scenario, True)
        jobs = []
        for start in starts:
            own_window = window(start.heading_deg, None, WINDOW_DEG)
            values = scenario_values(scenario, window_deg=own_window)
            guess = self.guess(free, start.guess, values, unit_vector(start.heading_deg))
            variant = start_variant(free.shape.release_model)
            jobs.append(Job(values, guess, variant, start.heading_deg))
        if ENVELOPE_OPINION:
            first = jobs[0].values
            envelope = envelope_guess(free, first, unit_vector(starts[0].heading_deg))
            jobs.append(Job(first, envelope, OPINION_VARIANT, starts[0].heading_deg))
        raws = self._solve_jobs(free, jobs, fixed_durations(scenario), deadline)
        attempts = []
        for job, raw in zip(jobs, raws, strict=True):
            if raw is None:
                continue
            figures.count(raw)
            if job.variant != OPINION_VARIANT:
                figures.headings_tried_deg.append(job.center_deg)
            if _in_window(job, raw):
                attempts.append(Attempt(raw, None))
        return attempts

    def _solve_jobs(
        self,
        free: CompiledProblem,
        jobs: list[Job],
        tau: dict[str, float] | None,
        deadline: float,
    ) -> list[RawSolution | None]:
        """Each job's solution in their order (None: not solved, past the deadline).

        This process solves from the front, the helper from the back, one job at a time:
        the last (the envelope guess's opinion) at once, and the one before it when that
        answer is in and two jobs are left, so that three starts and the opinion take two
        solves' time on two cores, not three."""
        raws: list[RawSolution | None] = [None] * len(jobs)

        def spent() -> bool:
            # Past the deadline the next job waits only while nothing is accepted yet (in
            # its own window: an answer at a window's edge is another basin's).
            return time.perf_counter() > deadline and any(
                _in_window(job, raw) for job, raw in zip(jobs, raws, strict=True)
            )

        front, back = 0, len(jobs)
        pending = back - 1 if self._hand(free, jobs[back - 1], tau) else None
        back -= pending is not None
        while front < back and not spent():
            job = jobs[front]
            raws[front] = free.solve(job.values, job.guess, fixed_tau=tau, variant=job.variant)
            front += 1
            if pending is not None and front < back - 1:
                raws[pending], helped = self._collect(free, jobs[pending], tau)
                # A helper that failed is dropped: a new one would build its problems first.
                handed = helped and not spent() and self._hand(free, jobs[back - 1], tau)
                pending = back - 1 if handed else None
                back -= pending is not None
        if pending is not None:
            raws[pending], _ = self._collect(free, jobs[pending], tau)
        return raws

    def _hand(self, free: CompiledProblem, job: Job, tau: dict[str, float] | None) -> bool:
        """Whether the helper took ``job``."""
        return self._helper is not None and self._helper.submit(
            "solve", free.shape, False, job.values, job.guess, fixed_tau=tau, variant=job.variant
        )

    def _collect(
        self, free: CompiledProblem, job: Job, tau: dict[str, float] | None
    ) -> tuple[RawSolution, bool]:
        """The helper's answer to ``job`` (True), or the job solved here when the helper
        failed (False)."""
        raw = self._helper.result() if self._helper is not None else None
        if raw is not None:
            return raw, True
        return free.solve(job.values, job.guess, fixed_tau=tau, variant=job.variant), False

    @staticmethod
    def guess(
        problem: CompiledProblem,
        blocks: np.ndarray,
        values: OcpParameters[float],
        heading: tuple[float, float],
    ) -> np.ndarray:
        """The free-heading vector of a neighbour's blocks, its approach moved so that it
        starts at the query's start (the shift fades out by the release node)."""
        parts = problem.layout.unpack(np.concatenate([np.asarray(blocks, dtype=float), heading]))
        X = parts["X"].copy()
        fade = np.clip(1.0 - np.arange(len(X)) / problem.shape.approach, 0.0, 1.0)
        X[:, 0] += fade * (values.px0 - X[0, 0])
        X[:, 2] += fade * (values.pz0 - X[0, 2])
        parts["X"] = X
        return problem.layout.pack(parts)
