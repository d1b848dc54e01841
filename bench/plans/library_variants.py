"""The library's start settings against the full search on many unseen scenarios.

The full search's cost of each scenario is computed once and cached (``--cache``);
then the library planner plans every scenario with the settings given, one core
(no helper), and prints how many are worse than 0.1 % of the full search, the solves
and iterations per plan and the wall time. Run two settings at once, one per core, to
compare their wall times in a pair (bench/README.md, "Cold starts").

    .venv/bin/python -m bench.plans.library_variants [--seeds 1 7 9] [--per-model 20]
        [--set MAX_CANDIDATES=4] [--set START_VARIANT=null]

``--set NAME=JSON`` sets a constant of :mod:`planner.library.start` first.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import planner.library.start as library_start
from bench.plans.scenarios import random_scenarios
from planner import Planner, ScenarioError
from planner.model.feasibility import check_scenario
from planner.model.release import RELEASE_MODELS
from planner.model.scenario import Scenario

QUALITY_SHARE = 0.001
SEEDS = (1, 7, 9, 11, 13, 15, 17, 19, 21, 23)
"""The seeds of bench/README.md's 600 unseen scenarios (20 per release model each)."""


def unseen(seeds: list[int], per_model: int) -> Iterator[tuple[str, dict[str, Any]]]:
    """(name, request) of each scenario the physics does not rule out before solving."""
    for seed in seeds:
        for model in RELEASE_MODELS:
            for i, asked in enumerate(random_scenarios(per_model, model, seed)):
                request = {**asked, "risk": {"samples": 0}, "conventional": {"enabled": False}}
                try:
                    check_scenario(Scenario.from_dict(request))
                except ScenarioError:
                    continue
                yield f"{seed}/{model}#{i}", request


def full_costs(requests: list[tuple[str, dict[str, Any]]], cache: Path) -> dict[str, Any]:
    """The full search's cost of each request (None: not optimal), cached in ``cache``."""
    known = json.loads(cache.read_text()) if cache.exists() else {}
    missing = [(name, request) for name, request in requests if name not in known]
    if missing:
        full = Planner(helper=False, library=False)
        full.warm_up()
        for name, request in missing:
            result = full.plan(request, max_wall_s=60.0)
            known[name] = result.raw.cost if result.status == "optimal" and result.raw else None
        full.close()
        cache.write_text(json.dumps(known))
    return known


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=list(SEEDS))
    parser.add_argument("--per-model", type=int, default=20)
    parser.add_argument("--set", action="append", default=[], metavar="NAME=JSON")
    parser.add_argument("--cache", type=Path, default=Path("/tmp/firedrop-full-costs.json"))
    args = parser.parse_args(argv)
    settings = {}
    for item in args.set:
        name, _, value = item.partition("=")
        if not hasattr(library_start, name):
            parser.error(f"--set {item}: planner.library.start has no {name}")
        settings[name] = json.loads(value)
        setattr(library_start, name, settings[name])
    requests = list(unseen(args.seeds, args.per_model))
    today = full_costs(requests, args.cache)
    planner = Planner(helper=False, library=True)
    planner.warm_up()
    worse, solves, iterations, wall, compared = [], 0, 0, 0.0, 0
    for name, request in requests:
        best = today.get(name)
        if best is None:
            continue
        started = time.perf_counter()
        result = planner.plan(request, max_wall_s=60.0)
        wall += time.perf_counter() - started
        compared += 1
        solves, iterations = solves + result.solver.solves, iterations + result.solver.iterations
        cost = result.raw.cost if result.status == "optimal" and result.raw else math.inf
        if cost > best + QUALITY_SHARE * abs(best):
            worse.append(f"{name} {100 * (cost - best) / abs(best):.2f} %")
    print(
        f"{settings or 'as shipped'}: {len(worse)} of {compared} worse than 0.1 %; solves "
        f"per plan {solves / compared:.2f}, iterations {iterations / compared:.1f}, wall "
        f"{wall:.1f} s; {worse}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
