"""Warm re-plans: p50/p95/p99 of each re-plan path, every arm against the baseline in one run.

From each plan the state moves 0.1-0.5 s along it (as in :mod:`bench.plans.bench_planner`),
and each arm re-plans from it twice: in the same wind, and with the wind 0.5 m/s
stronger. Scenarios: the paper's experiment and ``--per-model`` seeded random ones
per release model (:mod:`bench.plans.scenarios`). The arms take turns on every re-plan
(the order rotates), so that the machine's noise hits all of them alike:

- ``executor``: today's executor path before issue 39 (``Planner.replan`` from the
  planner's own plan, then the new plan's ``to_dict``, which the loop adopted), the
  baseline by default;
- ``lean``: the executor's path now (:class:`flight.executor.replanning.Replanner`:
  ``Planner.replan_lean`` and its ``flight_dict``, :mod:`planner.replan.lean`);
- ``lean-newton``: that with the active-set Newton steps of
  :mod:`planner.compiled.newton` first and IPOPT where they do not converge;
- ``ipopt`` / ``newton``: ``Planner.replan`` from the stored plan's dict, no ``to_dict``
  (the service's solve), IPOPT's warm solve or the Newton steps first.

Printed per scenario class and arm: p50 / p95 / p99 ms (the median over ``--repeats`` of
each re-plan, then the percentiles over re-plans), the median ratio to the baseline
re-plan by re-plan, and the largest deviation of the answer from the baseline's
(cost, release position, release time); then ``uptime``'s load. ``--split`` prints where
one re-plan's time goes, part by part (:mod:`bench.replan.replan_split`).

    .venv/bin/python -m bench.replan.bench_replan [--per-model 10] [--seed 1] [--repeats 3]
        [--arms executor lean lean-newton ipopt newton] [--split]
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from bench.plans.bench_planner import NO_RISK, _state_after
from bench.plans.scenarios import paper_experiment, random_scenarios
from bench.replan.replan_split import print_split
from planner import Planner, ScenarioError
from planner.compiled.codegen import cache_dir


@dataclass
class Case:
    """One re-plan to time: the plan, the state along it, the wind (None: the plan's)."""

    name: str
    plan: dict
    state: dict
    wind: dict | None
    result: Any = None  # the plan as the planner made it (the executor's previous plan)


@dataclass
class ArmFigures:
    ms: dict[int, list[float]] = field(default_factory=dict)  # case -> times
    answers: dict[int, tuple[float, np.ndarray, float]] = field(default_factory=dict)
    failed: int = 0
    iterations: dict[int, int] = field(default_factory=dict)  # case -> IPOPT's (Newton's)


def cases(
    planner: Planner,
    per_model: int,
    seed: int,
    paper: int,
    models: tuple[str, ...] = ("immediate", "pump", "bucket"),
) -> list[Case]:
    """The plans and the states to re-plan from (two re-plans each)."""
    rng = np.random.default_rng(seed)
    classes = [("paper experiment", [paper_experiment()] * paper)]
    classes += [(f"random {m}", random_scenarios(per_model, m, seed)) for m in models]
    out = []
    for name, requests in classes:
        for asked in requests:
            request = {**asked, "risk": NO_RISK}
            try:
                result = planner.plan(request, max_wall_s=10.0)
            except ScenarioError:
                continue
            if result.status != "optimal":
                continue
            plan = result.to_dict()
            shift = float(rng.uniform(0.1, 0.5))
            if shift >= 0.8 * plan["release"]["time_s"]:
                continue
            state = _state_after(plan, shift)
            wind = request["environment"]["wind"]
            # A re-plan's wind is the mean wind alone (no profile: schemas.ReplanRequest).
            stronger = {
                "speed_mps": wind["speed_mps"] + 0.5,
                "from_bearing_deg": wind["from_bearing_deg"],
            }
            out += [
                Case(name, plan, state, None, result),
                Case(name, plan, state, stronger, result),
            ]
    return out


def replan_request(case: Case) -> dict:
    """The re-plan request of ``case`` (``schemas.ReplanRequest`` as JSON)."""
    return {"state": case.state, "wind": case.wind}


ARMS = {
    "executor": ("executor", "ipopt"),
    "lean": ("lean", "ipopt"),
    "lean-newton": ("lean", "newton"),
    "ipopt": ("dict", "ipopt"),
    "newton": ("dict", "newton"),
}
"""Each arm's path (what is re-planned from, what is returned) and warm solver."""

TUNED = {
    # The warm point trusted more: pushed 1e-6 inside its bounds, the barrier at 1e-9.
    "lean-trust": {
        "mu_init": 1e-9,
        "warm_start_bound_push": 1e-6,
        "warm_start_bound_frac": 1e-6,
        "warm_start_slack_bound_push": 1e-6,
        "warm_start_slack_bound_frac": 1e-6,
        "warm_start_mult_bound_push": 1e-6,
    },
    # Every Newton step taken whole: no line search (the SQP-RTI spirit on IPOPT).
    "lean-fullstep": {"accept_every_trial_step": "yes"},
    # The KKT system as IPOPT scales it by default, without the gradient-based scaling.
    "lean-noscale": {"nlp_scaling_method": "none"},
}
"""Lean arms on IPOPT's warm solver with these options over today's warm ones
(``planner.compiled.solver_options.WARM_IPOPT``)."""
ARMS.update({name: ("lean", "ipopt") for name in TUNED})

_WARM: dict[tuple[int, str], tuple[dict, Any]] = {}
"""Each problem's warm options and solver per tuning (built once, swapped in per arm)."""


def use_arm(planner: Planner, arm: str) -> None:
    """Point the planner's warm re-plans at ``arm``'s solver (and IPOPT options)."""
    tuning = arm if arm in TUNED else "today"
    for _, problem in planner.problems.items():
        problem.replan_solver = ARMS[arm][1]
        options, solvers = problem._variant_options, problem._solvers
        today = _WARM.get((id(problem), "today"))
        if today is None:
            problem.variant("warm")  # built now, once: today's options
            today = _WARM[(id(problem), "today")] = (options["warm"], solvers["warm"])
        if (id(problem), tuning) not in _WARM:
            options["warm"] = {**today[0], **TUNED[tuning]}
            solvers.pop("warm")
            problem.variant("warm")
            _WARM[(id(problem), tuning)] = (options["warm"], solvers["warm"])
        options["warm"], solvers["warm"] = _WARM[(id(problem), tuning)]


def replan_once(planner: Planner, case: Case, arm: str) -> tuple[Any, dict | None]:
    """One re-plan of ``case`` by ``arm``'s path: what it made, and for the executor's
    paths the dict the loop adopts (None for the service's solve)."""
    path = ARMS[arm][0]
    if path == "lean":
        lean = planner.replan_lean(case.result, replan_request(case))
        return lean, lean.flight_dict() if lean.status == "optimal" else None
    result = planner.replan(case.plan if path == "dict" else case.result, replan_request(case))
    return result, result.to_dict() if path == "executor" and result.status == "optimal" else None


def answer(made: Any, adopted: dict | None) -> tuple[float, np.ndarray, float]:
    """(J, release position, release time) of a re-plan."""
    release = (adopted or made.to_dict())["release"]
    return float(made.manoeuvre.cost), np.asarray(release["position_m"]), release["time_s"]


def run(planner: Planner, all_cases: list[Case], arms: list[str], repeats: int):
    """Each arm's re-plans of every case, in turns."""
    figures = {arm: ArmFigures() for arm in arms}
    for i, case in enumerate(all_cases):
        for r in range(repeats):
            k = (i + r) % len(arms)
            for arm in arms[k:] + arms[:k]:
                use_arm(planner, arm)
                started = time.perf_counter()
                made, adopted = replan_once(planner, case, arm)
                elapsed = (time.perf_counter() - started) * 1e3
                if made.status != "optimal":
                    figures[arm].failed += 1
                    continue
                figures[arm].ms.setdefault(i, []).append(elapsed)
                if r == 0:
                    figures[arm].answers[i] = answer(made, adopted)
                    solver = made.figures if ARMS[arm][0] == "lean" else made.solver
                    figures[arm].iterations[i] = solver.iterations
    return figures


def report(all_cases: list[Case], figures: dict[str, ArmFigures], planner: Planner) -> None:
    base = next(iter(figures.values()))
    print(
        "| scenario class | arm | n | p50 / p95 / p99 ms | ratio to baseline (median) "
        "| max |dJ| | max release dx m | max release dt s | iterations (mean) | failed |"
    )
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name in [*dict.fromkeys(c.name for c in all_cases), "all"]:
        indices = [i for i, c in enumerate(all_cases) if name in ("all", c.name)]
        for arm, fig in figures.items():
            done = [i for i in indices if i in fig.ms and i in base.ms]
            if not done:
                continue
            ms = [float(np.median(fig.ms[i])) for i in done]
            ratio = np.median([np.median(fig.ms[i]) / np.median(base.ms[i]) for i in done])
            both = [i for i in done if i in fig.answers and i in base.answers]
            dj = max(abs(fig.answers[i][0] - base.answers[i][0]) for i in both)
            dx = max(float(np.max(np.abs(fig.answers[i][1] - base.answers[i][1]))) for i in both)
            dt = max(abs(fig.answers[i][2] - base.answers[i][2]) for i in both)
            iterations = np.mean([fig.iterations[i] for i in both])
            print(
                f"| {name} | {arm} | {len(done)} | {np.percentile(ms, 50):.2f} / "
                f"{np.percentile(ms, 95):.2f} / {np.percentile(ms, 99):.2f} | {ratio:.3f} "
                f"| {dj:.1e} | {dx:.1e} | {dt:.1e} | {iterations:.1f} "
                f"| {fig.failed} |"
            )
    tries = sum(p.newton_tries for _, p in planner.problems.items())
    converged = sum(p.newton_converged for _, p in planner.problems.items())
    compiled = sum(1 for _, p in planner.problems.items() if p.library is not None)
    print(f"\nNewton steps converged in {converged} of {tries} warm solves (IPOPT the rest)")
    print(f"solvers: {compiled} of {len(planner.problems)} on compiled libraries ({cache_dir()})")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--per-model", type=int, default=10)
    parser.add_argument("--paper-repeats", type=int, default=3)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--arms", nargs="+", default=["executor", "lean"], help="the first is the baseline"
    )
    parser.add_argument("--split", action="store_true", help="where a re-plan's time goes")
    args = parser.parse_args(argv)
    unknown = set(args.arms) - set(ARMS)
    if unknown:
        parser.error(f"unknown arms {sorted(unknown)}: use {', '.join(ARMS)}")
    print(f"load before: {load()}")
    planner = Planner(helper=False)
    try:
        all_cases = cases(planner, args.per_model, args.seed, args.paper_repeats)
        # Build each shape's warm solver (and Newton pattern) before timing: one re-plan
        # of each class in every arm.
        first = {c.name: c for c in reversed(all_cases)}.values()
        for case in first:
            for arm in args.arms:
                use_arm(planner, arm)
                replan_once(planner, case, arm)
        for _, problem in planner.problems.items():
            problem.newton_tries = problem.newton_converged = 0
        figures = run(planner, all_cases, args.arms, args.repeats)
        report(all_cases, figures, planner)
        if args.split:
            use_arm(planner, "ipopt")
            print_split(planner, all_cases, args.repeats)
    finally:
        use_arm(planner, "ipopt")
        planner.close()
    print(f"load after: {load()}")
    return 0


def load() -> str:
    """``uptime``'s load averages (1, 5, 15 min)."""
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


if __name__ == "__main__":
    raise SystemExit(main())
