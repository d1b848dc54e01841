"""Building the problems: ``DropProblem`` of today's tree against a git revision's, in one run.

Not part of ``make bench``: the measurement behind bench/README.md's "Building a
problem". Every problem a default request meets (3 release models x fixed heading,
free heading and the sweep's mesh: what ``Planner.warm_up`` builds) is built by
planner/ocp/problem.py of ``--baseline-rev`` loaded beside today's, the two taking
turns ``--repeats`` times. It prints each problem's median build time in both and
their ratio, the time of IPOPT's build on CasADi's VM from today's NLP, and whether
the two NLPs give the same f, g and constraint Jacobian at a random point.

    .venv/bin/python -m bench.problems.bench_build [--repeats 5] [--baseline-rev 5bb2ab7]
"""

from __future__ import annotations

import argparse
import time
from types import ModuleType
from typing import Any

import casadi as ca
import numpy as np

from bench.plans.revision import load_revision
from planner.compiled.problems import request_shapes
from planner.model.scenario import Nodes
from planner.ocp import problem as today
from planner.ocp.layout import ProblemShape

BASELINE_REV = "82149a2"
"""The tree before each stage's F became one CasADi function (stop 30)."""


def built_s(module: ModuleType, shape: ProblemShape) -> tuple[float, object]:
    began = time.perf_counter()
    built = module.DropProblem(shape)
    return time.perf_counter() - began, built


def same_nlp(a, b, rng: np.random.Generator) -> bool:
    """Whether f, g and the constraint Jacobian of the two problems agree bit for bit."""
    values = []
    for problem in (a, b):
        nlp = problem.nlp
        jacobian = ca.jacobian(nlp["g"], nlp["x"])
        values.append(ca.Function("check", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"], jacobian]))
    w = rng.uniform(0.2, 1.5, a.w.numel())
    p = rng.uniform(0.2, 1.5, a.p.numel())
    pairs = zip(values[0](w, p), values[1](w, p), strict=True)
    return all(np.array_equal(np.array(x), np.array(y), equal_nan=True) for x, y in pairs)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--baseline-rev", default=BASELINE_REV)
    args = parser.parse_args(argv)
    baseline = load_revision(args.baseline_rev, "planner/ocp/problem.py")
    rng = np.random.default_rng(1)
    print(
        f"| problem | {args.baseline_rev} ms | today ms | ratio | IPOPT on the VM ms | "
        "same f, g, Jacobian |"
    )
    print("|---|---:|---:|---:|---:|:---:|")
    totals = [0.0, 0.0, 0.0]
    for shape, _ in request_shapes(Nodes()):
        times: dict[str, list[float]] = {"baseline": [], "today": []}
        built: dict[str, Any] = {}  # the last of each, for the checks below
        for _ in range(args.repeats):
            for name, module in (("baseline", baseline), ("today", today)):
                seconds, built[name] = built_s(module, shape)
                times[name].append(seconds)
        old, new = np.median(times["baseline"]) * 1e3, np.median(times["today"]) * 1e3
        began = time.perf_counter()
        ca.nlpsol("vm", "ipopt", built["today"].nlp, {"print_time": False})
        ipopt_ms = (time.perf_counter() - began) * 1e3
        same = same_nlp(built["baseline"], built["today"], rng)
        totals = [totals[0] + old, totals[1] + new, totals[2] + ipopt_ms]
        print(
            f"| {shape.key} | {old:.0f} | {new:.0f} | {new / old:.2f} | {ipopt_ms:.0f} | "
            f"{'yes' if same else 'NO'} |"
        )
    print(
        f"| all {len(request_shapes(Nodes()))} | {totals[0]:.0f} | {totals[1]:.0f} | "
        f"{totals[1] / totals[0]:.2f} | {totals[2]:.0f} | |"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
