"""A solver worker's warm-up at the default request's nodes against FIREDROP_WARM_UP_NODES.

Not part of ``make bench``: the measurement behind bench/README.md's "A worker's
warm-up". Each sample is a fresh interpreter doing what a worker does at start
(``server.pool.worker.start_planner``: a ``Planner`` and its ``warm_up``), waiting for
its helper process to finish its share, then closing it; the two node counts take
turns ``--repeats`` times. It prints, per node count, the median seconds the worker
took to be ready and the median CPU seconds of the whole sample (the worker, its helper
and the imports), and their ratios to the default's: what every service start and
every restart after a kill costs a core.

    .venv/bin/python -m bench.problems.bench_warm_up [--repeats 3] [--nodes 12,4,12]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys

SAMPLE = """
import json, os, resource, sys, time
os.environ.setdefault("OMP_NUM_THREADS", "1")
from planner import Planner
from server.pool.worker import warm_up_nodes
planner = Planner()
ready_s = planner.warm_up(warm_up_nodes())
while not planner._helper._warmed():  # the helper's builds are the warm-up's too
    time.sleep(0.05)
planner.close()
cpu = [resource.getrusage(who) for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN)]
print(json.dumps({"ready_s": ready_s, "cpu_s": sum(u.ru_utime + u.ru_stime for u in cpu)}))
"""


def sample(nodes: str) -> dict:
    """One fresh worker's warm-up; ``nodes`` is FIREDROP_WARM_UP_NODES ("" the default)."""
    env = {**os.environ, "FIREDROP_WARM_UP_NODES": nodes}
    done = subprocess.run(
        [sys.executable, "-c", SAMPLE], env=env, capture_output=True, text=True, check=True
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--nodes", default="12,4,12", help="the FIREDROP_WARM_UP_NODES to compare")
    args = parser.parse_args(argv)
    runs: dict[str, list[dict]] = {"": [], args.nodes: []}
    for _ in range(args.repeats):
        for nodes, samples in runs.items():
            samples.append(sample(nodes))
    base = {key: statistics.median(s[key] for s in runs[""]) for key in ("ready_s", "cpu_s")}
    print(f"{'warm-up nodes':16s} {'ready s':>8s} {'ratio':>6s} {'cpu s':>7s} {'ratio':>6s}")
    for nodes, samples in runs.items():
        ready = statistics.median(s["ready_s"] for s in samples)
        cpu = statistics.median(s["cpu_s"] for s in samples)
        label = nodes or "default 40,10,40"
        print(
            f"{label:16s} {ready:8.2f} {ready / base['ready_s']:6.2f} "
            f"{cpu:7.2f} {cpu / base['cpu_s']:6.2f}"
        )
    print(f"medians of {args.repeats} fresh interpreters each, taking turns")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
