"""The requested mesh at one fixed heading, from another mesh's solution or the envelope guess."""

from __future__ import annotations

from planner.compiled.problems import ProblemCache
from planner.model.scenario import Scenario
from planner.ocp.layout import RawSolution
from planner.ocp.values import fixed_durations, scenario_values
from planner.report.result import SolverFigures
from planner.search.attempts import ACCEPTED, Attempt, first_success
from planner.search.guess import envelope_guess
from planner.search.resample import resample


def solve_fixed(
    problems: ProblemCache,
    scenario: Scenario,
    heading: tuple[float, float],
    figures: SolverFigures,
    start: RawSolution | None = None,
) -> Attempt:
    """Solve at ``heading`` from ``start`` (resampled) or the envelope guess; when neither
    is accepted, solve the coarse sweep mesh first and start from its solution."""
    problem = problems.requested(scenario, False)
    values = scenario_values(scenario, heading_xy=heading)
    tau = fixed_durations(scenario)
    guesses = [envelope_guess(problem, values, heading)]
    if start is not None:
        guesses.insert(0, resample(start.parts, start.shape, problem))
    raw = first_success(problem, values, guesses, figures, tau)
    if raw.return_status not in ACCEPTED:
        coarse = problems.sweep(scenario)
        c_guess = envelope_guess(coarse, values, heading)
        c_raw = first_success(coarse, values, [c_guess], figures, tau)
        if c_raw.return_status in ACCEPTED:
            guess = resample(c_raw.parts, coarse.shape, problem)
            raw = first_success(problem, values, [guess], figures, tau)
    return Attempt(raw, heading)
