"""One solve and what is made of it: accepted or not, the better of two, the first success.

Every start of the heading search (a guess, a neighbour's solution) goes
through these, so "accepted" means one thing everywhere: IPOPT's own success
or its acceptable level.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.compiled.solvers import CompiledProblem
from planner.ocp.layout import RawSolution
from planner.ocp.parameters import OcpParameters
from planner.report.result import SolverFigures

ACCEPTED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")

Values = OcpParameters[float]
FixedTau = dict[str, float] | None


@dataclass
class Attempt:
    """A candidate plan: the solution and, for a fixed-heading solve, its x_T."""

    raw: RawSolution
    heading_xy: tuple[float, float] | None


def accepted(raw: RawSolution) -> RawSolution | None:
    return raw if raw.return_status in ACCEPTED else None


def better(a: RawSolution, b: RawSolution) -> RawSolution:
    """The accepted one of lower cost (``a`` when neither is accepted)."""
    if b.return_status in ACCEPTED and (a.return_status not in ACCEPTED or b.cost < a.cost):
        return b
    return a


def first_success(
    problem: CompiledProblem,
    values: Values,
    guesses: list[np.ndarray],
    figures: SolverFigures,
    fixed_tau: FixedTau,
) -> RawSolution:
    """Solve cold from each guess in turn until one is accepted; the last solution otherwise."""
    raw = None
    for guess in guesses:
        raw = problem.solve(values, guess, fixed_tau=fixed_tau)
        figures.count(raw)
        if raw.return_status in ACCEPTED:
            break
    assert raw is not None, "first_success needs at least one guess"
    return raw


def continue_from(
    problem: CompiledProblem,
    values: Values,
    neighbour: RawSolution,
    figures: SolverFigures,
    fixed_tau: FixedTau,
) -> RawSolution | None:
    """Solve from a neighbouring heading's solution and multipliers (warm)."""
    raw = problem.solve(
        values,
        neighbour.w,
        fixed_tau=fixed_tau,
        lam_w=neighbour.lam_w,
        lam_g=neighbour.lam_g,
        variant="warm",
    )
    figures.count(raw)
    return accepted(raw)


def neighbours(i: int, count: int, circular: bool) -> list[int]:
    """Indices next to sweep point ``i`` (around the circle, or along the sector)."""
    around = [(i - 1) % count, (i + 1) % count] if circular else [i - 1, i + 1]
    return [j for j in dict.fromkeys(around) if 0 <= j < count and j != i]
