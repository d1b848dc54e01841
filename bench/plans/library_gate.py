"""The library's quality gate on unseen scenarios, one seed: costs, solves, iterations, wall.

The loop of tests/planner/library/test_library.py's gate for any seed of
``bench.plans.scenarios.random_scenarios``: each scenario planned with the library and with
today's full search (the library off), one core each (no helper), both warmed up and
interleaved so that machine noise hits both; a library plan is worse when its cost is
more than 0.1 % above the full search's.

    .venv/bin/python -m bench.plans.library_gate --seed 9 [--per-model 15]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from bench.plans.library_variants import QUALITY_SHARE, unseen
from planner import Planner


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--per-model", type=int, default=15)
    args = parser.parse_args(argv)
    planners = {"library": Planner(helper=False, library=True)}
    planners["full"] = Planner(helper=False, library=False)
    for planner in planners.values():
        planner.warm_up()  # the builds are not the plans' time
    figures: dict[str, dict[str, list[float]]] = {
        name: {"solves": [], "iterations": [], "wall_s": []} for name in planners
    }
    worse, compared = [], 0
    for scenario, request in unseen([args.seed], args.per_model):
        results = {}
        for name, planner in planners.items():
            started = time.perf_counter()
            results[name] = planner.plan(request, max_wall_s=60.0)
            figures[name]["wall_s"].append(time.perf_counter() - started)
            figures[name]["solves"].append(results[name].solver.solves)
            figures[name]["iterations"].append(results[name].solver.iterations)
        ours, today = results["library"], results["full"]
        if today.status != "optimal" or today.raw is None:
            continue
        compared += 1
        cost = ours.raw.cost if ours.status == "optimal" and ours.raw else math.inf
        if cost > today.raw.cost + QUALITY_SHARE * abs(today.raw.cost):
            worse.append(f"{scenario}: {cost:.4f} against {today.raw.cost:.4f}")
    print(
        f"seed {args.seed}: {len(worse)} of {compared} worse than 0.1 % {worse}"
        " (scenarios the physics rules out before solving left out)"
    )
    for name, columns in figures.items():
        print(
            f"  {name}: solves per plan {np.mean(columns['solves']):.2f}, iterations per plan "
            f"{np.mean(columns['iterations']):.1f}, wall {np.sum(columns['wall_s']):.1f} s"
        )
    ratio = np.sum(figures["library"]["wall_s"]) / np.sum(figures["full"]["wall_s"])
    print(f"  wall, library / full: {ratio:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
