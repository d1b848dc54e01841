"""Warm re-plans: p50/p95 of ``Planner.replan``, each arm against the baseline in one run.

From each plan the state moves 0.1-0.5 s along it (as in :mod:`bench.bench_planner`),
and each arm re-plans from it twice: in the same wind, and with the wind 0.5 m/s
stronger. Scenarios: the paper's experiment and ``--per-model`` seeded random ones
per release model (:mod:`bench.scenarios`). The arms take turns on every re-plan
(the order rotates), so that the machine's noise hits all of them alike:

- ``ipopt``: the warm re-plan (:mod:`planner.replan.warm`) with IPOPT's warm solve,
  the baseline;
- ``newton``: the same, with the active-set Newton steps of
  :mod:`planner.compiled.newton` first and IPOPT where they do not converge.

Printed per scenario class and arm: p50 / p95 / p99 ms (the median over ``--repeats`` of
each re-plan, then the percentiles over re-plans), the median ratio to the baseline
re-plan by re-plan, and the largest deviation of the answer from the baseline's
(cost, release position, release time).

    .venv/bin/python -m bench.bench_replan [--per-model 10] [--seed 1] [--repeats 3]
        [--arms ipopt newton] [--from-result]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from bench.bench_planner import NO_RISK, _state_after
from bench.scenarios import paper_experiment, random_scenarios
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


def use_arm(planner: Planner, arm: str) -> None:
    """Point the planner's warm re-plans at ``arm``'s solver."""
    for _, problem in planner.problems.items():
        problem.replan_solver = "newton" if arm == "newton" else "ipopt"


def run(
    planner: Planner,
    all_cases: list[Case],
    arms: list[str],
    repeats: int,
    from_result: bool = False,
):
    """Each arm's re-plans of every case, in turns; ``from_result``: from the plan as the
    planner made it (the executor's in-process path) instead of its stored dict, and the
    new plan's dict (what the executor hands its flight loop) timed too."""
    figures = {arm: ArmFigures() for arm in arms}
    for i, case in enumerate(all_cases):
        previous = case.result if from_result else case.plan
        for r in range(repeats):
            k = (i + r) % len(arms)
            for arm in arms[k:] + arms[:k]:
                use_arm(planner, arm)
                started = time.perf_counter()
                result = planner.replan(previous, replan_request(case))
                if from_result and result.status == "optimal":
                    result.to_dict()
                elapsed = (time.perf_counter() - started) * 1e3
                if result.status != "optimal":
                    figures[arm].failed += 1
                    continue
                figures[arm].ms.setdefault(i, []).append(elapsed)
                if r == 0:
                    plan = result.to_dict()
                    figures[arm].answers[i] = (
                        plan["cost"]["total"],
                        np.asarray(plan["release"]["position_m"]),
                        plan["release"]["time_s"],
                    )
    return figures


def report(all_cases: list[Case], figures: dict[str, ArmFigures], planner: Planner) -> None:
    base = figures.get("ipopt") or next(iter(figures.values()))
    print(
        "| scenario class | arm | n | p50 / p95 / p99 ms | ratio to baseline (median) "
        "| max |dJ| | max release dx m | max release dt s | failed |"
    )
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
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
            print(
                f"| {name} | {arm} | {len(done)} | {np.percentile(ms, 50):.2f} / "
                f"{np.percentile(ms, 95):.2f} / {np.percentile(ms, 99):.2f} | {ratio:.3f} "
                f"| {dj:.1e} | {dx:.1e} | {dt:.1e} "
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
    parser.add_argument("--arms", nargs="+", default=["ipopt", "newton"])
    parser.add_argument(
        "--from-result",
        action="store_true",
        help="re-plan from the planner's own plan as the executor does, its dict included",
    )
    args = parser.parse_args(argv)
    unknown = set(args.arms) - {"ipopt", "newton"}
    if unknown:
        parser.error(f"unknown arms {sorted(unknown)}: use ipopt, newton")
    planner = Planner(helper=False)
    try:
        all_cases = cases(planner, args.per_model, args.seed, args.paper_repeats)
        # Build each shape's warm solver (and Newton pattern) before timing: one re-plan
        # of each class in every arm.
        first = {c.name: c for c in reversed(all_cases)}.values()
        for case in first:
            for arm in args.arms:
                use_arm(planner, arm)
                planner.replan(case.plan, replan_request(case))
        for _, problem in planner.problems.items():
            problem.newton_tries = problem.newton_converged = 0
        figures = run(planner, all_cases, args.arms, args.repeats, args.from_result)
        if args.from_result:
            print("re-plans from the planner's own plans, each new plan's dict included")
        report(all_cases, figures, planner)
    finally:
        use_arm(planner, "ipopt")
        planner.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
