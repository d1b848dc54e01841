"""Memory of compiled problems: a worker's resident set as it meets new node counts.

Plans one small request per node count (approach = recovery = n) on a
planner without its helper process, and prints the resident set after each,
once with the cache unbounded (each shape's cost) and once bounded by
``--max-shapes`` (the plateau). Run:

    .venv/bin/python -m bench.problems.bench_shape_memory --shapes 8 --max-shapes 9
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys


def _rss_mb() -> float:
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def measure(shapes: int, max_shapes: int) -> None:
    """Print RSS after warm-up and after each new shape (run in a fresh process)."""
    from planner import Planner

    planner = Planner(helper=False)
    planner.problems.max_shapes = max_shapes
    planner.warm_up()
    print(
        f"max_shapes {max_shapes}: after warm-up {len(planner.problems)} problems, "
        f"{_rss_mb():.0f} MB",
        flush=True,
    )
    for i in range(shapes):
        n = 30 + 6 * i
        request = {"payload": {"mass_kg": 0.85}, "nodes": {"approach": n, "recovery": n}}
        planner.plan(request, max_wall_s=5.0)
        print(
            f"  nodes {n}+{n}: {len(planner.problems)} problems, {_rss_mb():.0f} MB, "
            f"{planner.problems.evictions} dropped",
            flush=True,
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shapes", type=int, default=8)
    parser.add_argument("--max-shapes", type=int, default=9)
    parser.add_argument("--child", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child is not None:
        measure(args.shapes, args.child)
        return
    for bound in (10_000, args.max_shapes):
        command = [
            sys.executable,
            "-m",
            "bench.problems.bench_shape_memory",
            "--shapes",
            str(args.shapes),
            "--child",
            str(bound),
        ]
        subprocess.run(command, check=True, env={**os.environ, "OMP_NUM_THREADS": "1"})


if __name__ == "__main__":
    main()
