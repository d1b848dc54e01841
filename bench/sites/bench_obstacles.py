"""Plans that keep clear of obstacles against the same plans without them, in one process.

The tests' obstacles (tests/planner/airspace/test_obstacle_plans.py): a tree line 10 m
high across the northbound approach 18-24 m before the target, a power line over it
20 m before the target, and a no-fly zone south of the target that the heading search
must go around (heading sector 300-60 degrees). Each case is planned with and without its
obstacles, alternately, after one first plan of each (an obstacle shape builds its
problems on CasADi's VM: the cold path, printed, not in the medians). Prints per case
the median wall time of each, their ratio, IPOPT's iterations, whether each plan's
problem ran on a compiled library or the VM, and the per-request cost of putting the
obstacles in p (the corridor's distance profiles, one heading).

    .venv/bin/python -m bench.sites.bench_obstacles [--repeats 7]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
sys.path[:0] = [
    str(ROOT / "tests"),
    str(ROOT / "tests" / "planner"),
    str(ROOT / "tests" / "planner" / "airspace"),
]


def cases() -> dict[str, tuple[dict[str, Any], dict[str, Any]]]:
    """name -> (request without obstacles, the same with them)."""
    import test_obstacle_plans as t

    trees = t._polygon("obstacle", t.TREES, "tree line", height_m=t.TREES_TOP)
    school = t._polygon("no_fly", t.SCHOOL, "school")
    sector = {"constraints": {"heading_sector_deg": {"min_deg": 300.0, "max_deg": 60.0}}}
    return {
        "tree line, heading 0": (t.BASE, t._with(trees)),
        "tree line + power line, heading 0": (t.BASE, t._with(trees, t._wire("feeder"))),
        "no-fly zone, heading searched": ({**t.BASE, **sector}, t._with(school, **sector)),
    }


def timed(planner: Any, request: dict[str, Any]) -> tuple[float, Any]:
    started = time.perf_counter()
    result = planner.plan(request, max_wall_s=30.0)
    return time.perf_counter() - started, result


def compiled(planner: Any, result: Any) -> str:
    shape = result.raw.shape if result.raw is not None else None
    problem = None if shape is None else planner.problems._problems.get((shape, False))
    return "?" if problem is None else ("compiled" if problem.library else "VM")


def corridor_ms(request: dict[str, Any]) -> float:
    """Milliseconds to put the request's obstacles about the target and in p, one heading."""
    from planner.airspace.request import with_airspace
    from planner.model.scenario import Scenario

    began = time.perf_counter()
    scenario = with_airspace(Scenario.from_dict(request))
    scenario.airspace.corridor((0.0, 1.0), scenario.start.distance_m)
    return (time.perf_counter() - began) * 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    from planner import Planner

    planner = Planner()  # the tests' meshes (24/4/16): no compiled library, both on the VM
    ratios = []
    print(
        "case | without median s | with median s | ratio | iterations without / with | "
        "problem without / with | status | first plans without / with s | corridor ms"
    )
    for name, (plain, with_obstacles) in cases().items():
        cold_plain, _ = timed(planner, plain)
        cold_with, _ = timed(planner, with_obstacles)
        plain_s, with_s = [], []
        for _ in range(args.repeats):
            t, flat = timed(planner, plain)
            plain_s.append(t)
            t, kept = timed(planner, with_obstacles)
            with_s.append(t)
        ratio = statistics.median(with_s) / statistics.median(plain_s)
        ratios.append(ratio)
        print(
            f"{name} | {statistics.median(plain_s):.3f} | {statistics.median(with_s):.3f} | "
            f"{ratio:.2f} | {flat.solver.iterations} / {kept.solver.iterations} | "
            f"{compiled(planner, flat)} / {compiled(planner, kept)} | {kept.status} | "
            f"{cold_plain:.2f} / {cold_with:.2f} | {corridor_ms(with_obstacles):.1f}",
            flush=True,
        )
    print(f"median ratio {statistics.median(ratios):.2f}, worst {max(ratios):.2f}")


if __name__ == "__main__":
    main()
