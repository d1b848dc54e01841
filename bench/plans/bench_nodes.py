"""Node counts against accuracy and time: which meshes keep the verified miss under 0.5 m.

For the paper's experiment and seeded random scenarios (all three release
models), plans at each node count with the heading fixed (the one the default
mesh chooses), and prints the verified miss distance, the plan-versus-
re-flight gap, the minimum clearance and the plan's time, interleaved per
scenario so that machine noise hits all meshes alike.

    .venv/bin/python -m bench.plans.bench_nodes [--per-model 8]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from bench.plans.scenarios import paper_experiment, random_scenarios
from planner import Planner, ScenarioError
from planner.model.release import RELEASE_MODELS

MESHES = [(10, 3, 10), (16, 4, 16), (20, 5, 20), (30, 8, 30), (40, 10, 40), (60, 15, 60)]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--per-model", type=int, default=8)
    parser.add_argument("--seed", type=int, default=2)
    args = parser.parse_args(argv)
    planner = Planner()
    requests = [paper_experiment()]
    for model in RELEASE_MODELS:
        requests += random_scenarios(args.per_model, model, args.seed)
    figures = {mesh: {"miss": [], "gap": [], "clear": [], "ms": [], "failed": 0} for mesh in MESHES}
    for request in requests:
        try:
            base = planner.plan(request)
        except ScenarioError:
            continue
        if base.status != "optimal":
            continue
        heading = base.manoeuvre.heading_deg
        h_min = request["constraints"]["min_clearance_m"]
        for mesh in MESHES:
            fixed = {
                **request,
                "constraints": {
                    **request["constraints"],
                    "heading_deg": heading,
                    "heading_sector_deg": None,
                },
                "nodes": dict(zip(("approach", "release", "recovery"), mesh, strict=True)),
            }
            planner.plan(fixed)  # build and warm this mesh's problem outside the timing
            started = time.perf_counter()
            result = planner.plan(fixed)
            elapsed = (time.perf_counter() - started) * 1e3
            if result.status != "optimal":
                figures[mesh]["failed"] += 1
                continue
            v = result.verification
            figures[mesh]["miss"].append(v.miss_distance_m)
            figures[mesh]["gap"].append(v.max_state_error_m)
            figures[mesh]["clear"].append(v.min_clearance_m - h_min)
            figures[mesh]["ms"].append(elapsed)
    print(
        "| nodes (app/rel/rec) | plans | miss p50 / max m | plan vs re-flight max m "
        "| clearance below min, worst m | plan p50 ms | failed |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|")
    for mesh, f in figures.items():
        if not f["miss"]:
            continue
        print(
            f"| {mesh[0]}/{mesh[1]}/{mesh[2]} | {len(f['miss'])} | "
            f"{np.median(f['miss']):.3f} / {np.max(f['miss']):.3f} | {np.max(f['gap']):.3f} | "
            f"{max(0.0, -np.min(f['clear'])):.3f} | {np.median(f['ms']):.1f} | {f['failed']} |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
