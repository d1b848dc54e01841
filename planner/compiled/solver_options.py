"""IPOPT's options for the drop problems: cold solves, warm re-plans, the heading sweep.

Kept apart from the maths (:mod:`planner.ocp.problem`): options do not change the
compiled NLP functions, so tuning them never invalidates a compiled solver
(:mod:`planner.compiled.codegen` hashes the maths modules only). The measurements
behind each choice are in bench/HISTORY.md.
"""

from __future__ import annotations

WARM_IPOPT = {
    # Start from the given primal and dual point, pushed only 1e-3 inside its
    # bounds: the previous plan is nearly optimal (1e-9 took twice the iterations).
    "warm_start_init_point": "yes",
    "warm_start_bound_push": 1e-3,
    "warm_start_bound_frac": 1e-3,
    "warm_start_slack_bound_push": 1e-3,
    "warm_start_slack_bound_frac": 1e-3,
    "warm_start_mult_bound_push": 1e-3,
    # Near the optimum the barrier need not be steered: a fixed small mu takes
    # a fifth less time than the adaptive oracle, at the same costs.
    "mu_strategy": "monotone",
    "mu_init": 1e-6,
    # A re-plan is the MPC step: 1e-4 takes a tenth fewer iterations than 1e-5 at
    # costs within 1e-5; the re-flight checks the plan as ever.
    "tol": 1e-4,
    "acceptable_tol": 1e-4,
}
"""IPOPT options of the warm-start solver (re-planning)."""

DEFAULT_IPOPT = {
    "print_level": 0,
    "sb": "yes",
    "tol": 1e-6,
    "acceptable_tol": 1e-4,
    "acceptable_iter": 5,
    "max_iter": 400,
    "max_wall_time": 2.0,
    "mu_strategy": "adaptive",
    "linear_solver": "mumps",
    # The KKT systems here are small and well scaled (IPOPT scales the NLP), so
    # MUMPS's own scaling and a refinement step on every solve only cost time.
    "min_refinement_steps": 0,
    "mumps_permuting_scaling": 0,
    "mumps_scaling": 0,
    # Nor is each step's residual computed to check the linear solve: the same
    # iterations and costs, a few per cent faster.
    "fast_step_computation": "yes",
}

SWEEP_IPOPT = {"tol": 1e-4, "acceptable_tol": 1e-3, "max_iter": 40, "mu_strategy": "monotone"}
"""The sweep ranks headings: costs to 1e-4 are plenty, and a point that needs more than
40 iterations is in a poor family of dives (its neighbour's solution is the fallback).
A monotone barrier: fewer and cheaper iterations than adaptive on these cold solves."""

SWEEP_VARIANTS = {"warm": {**SWEEP_IPOPT, "max_iter": 25, "mu_strategy": "adaptive"}}
"""The sweep's warm solver: continuation from the neighbouring heading (about 9
iterations a 45-degree step); a step that needs more than 25 iterations falls back to
the envelope guess. Adaptive: a monotone barrier took more iterations here."""

LIBRARY_IPOPT = {"mu_strategy": "monotone", "mu_init": 1e-2}
"""The immediate release's library starts (:mod:`planner.library.start`): a
neighbour's solution is a dive of the same kind, and a barrier started small reaches it
without first walking back to the bounds' centre as the adaptive one does."""

LIBRARY_OPINION_IPOPT = {"max_iter": 25, "mu_strategy": "monotone"}
"""The library start's envelope-guess opinion (:mod:`planner.library.start`): the sweep's
opinion given up after 25 iterations instead of 40. On the 600 unseen scenarios of
bench/README.md no opinion that changed a plan took more than 22; the 9 % that ran
to 40 were the slowest job of their plans (bench/README.md, "Fewer solves a plan")."""

FROM_SOLUTION_IPOPT = {"mu_strategy": "monotone", "mu_init": 1e-3}
"""One solve from another problem's solution (the conventional drop from its plan's,
:meth:`planner.search.basin.BasinRefinement.from_solution`): a monotone barrier from
1e-3 instead of the adaptive one, 0.73-0.95x the time a solve (its iterations cheaper) at
the search's cost as often as the adaptive one (bench/README.md, "Fewer solves a library
plan"). From 1e-2 or 3e-3 some costs moved by 2e-4-1.4e-3."""

FULL_VARIANTS = {
    "opinion": {"max_iter": 40, "mu_strategy": "monotone"},
    "library": LIBRARY_IPOPT,
    "library_opinion": LIBRARY_OPINION_IPOPT,
    "from_solution": FROM_SOLUTION_IPOPT,
}
"""The requested mesh's other solvers: the envelope guess as a second opinion on the
refinement, given up after 40 iterations (the refinement from the sweep stands; a
monotone barrier: fewer iterations, each cheaper, at the same costs); the library's
starts and its opinion; the start from another problem's solution."""
