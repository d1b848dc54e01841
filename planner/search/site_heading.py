"""A basin of the heading sweep refined over a DEM: the heading by halving steps, then the mesh.

On the plane a basin is refined with the heading free (:mod:`planner.search.basin`).
Over a DEM the ground depends on the heading, and a fixed-heading problem carries the
profile of its own corridor (:meth:`planner.terrain.site.Site.profile`), so the heading
is refined by a search on the sweep's mesh instead: from the sweep's best heading of
the basin, the headings half a step either side are solved by continuation (primal and
dual, each with its corridor's profile) and the better one kept, the step halved, down
to :data:`FINEST_STEP_DEG`; then the requested mesh at that heading, from its solution.
Each trial corridor costs what its ground costs; a heading that cannot be flown (the
start in the ground, :func:`planner.model.feasibility.heading_problem`) is not tried.
"""

from __future__ import annotations

import time

from planner.compiled.problems import ProblemCache
from planner.model.environment import unit_vector
from planner.model.feasibility import heading_problem
from planner.model.scenario import Scenario
from planner.ocp.layout import RawSolution
from planner.ocp.values import fixed_durations, scenario_values
from planner.report.result import SolverFigures
from planner.search.attempts import Attempt, continue_from
from planner.search.fixed_heading import solve_fixed

FINEST_STEP_DEG = 10.0
"""The heading search over a DEM stops once its step is below this."""


def refine_on_site(
    problems: ProblemCache,
    scenario: Scenario,
    headings: list[float],
    sweep: list[RawSolution | None],
    i: int,
    figures: SolverFigures,
    deadline: float,
) -> Attempt:
    """The basin of sweep heading ``i`` refined over the scenario's DEM (module docstring)."""
    best, raw = headings[i], sweep[i]
    step = 0.5 * _spacing(headings, i)
    problem = problems.sweep(scenario)
    tau = fixed_durations(scenario)
    sector = scenario.constraints.heading_sector_deg
    while raw is not None and step >= FINEST_STEP_DEG and time.perf_counter() < deadline:
        centre = best
        for heading in (centre - step, centre + step):
            heading %= 360.0
            if not _inside(heading, sector) or heading_problem(scenario, heading) is not None:
                continue
            values = scenario_values(scenario, heading_xy=unit_vector(heading))
            trial = continue_from(problem, values, raw, figures, tau)
            figures.headings_tried_deg.append(heading)
            if trial is not None and trial.cost < raw.cost:
                best, raw = heading, trial
        step *= 0.5
    return solve_fixed(problems, scenario, unit_vector(best), figures, start=raw)


def _spacing(headings: list[float], i: int) -> float:
    """Degrees from sweep heading ``i`` to its nearer neighbour (the sweep's step)."""
    gaps = [abs((h - headings[i] + 180.0) % 360.0 - 180.0) for h in headings]
    others = [g for j, g in enumerate(gaps) if j != i and g > 0.0]
    return min(others) if others else 0.0


def _inside(heading: float, sector: tuple[float, float] | None) -> bool:
    """Whether ``heading`` lies in the clockwise sector (always, without one)."""
    if sector is None:
        return True
    lo, hi = sector
    return (heading - lo) % 360.0 <= (hi - lo) % 360.0 + 1e-9
