"""Probe: a problem's library with CasADi's straight-line functions against planner.ocp.blocks'.

Not part of ``make bench``: the measurement behind ``planner/blocks.py``
(bench/README.md, eighth and ninth sessions). The same problem is compiled
twice, once with CasADi's own ``nlp_g``, ``nlp_jac_g`` and ``nlp_hess_l``, once
with the blocked ones, and one random scenario (seed 1) is solved from the
same guess by both, interleaved so that machine noise hits both alike. It
prints the library sizes, each function's time per call inside IPOPT, the
solve times, iterations and costs.

    .venv/bin/python -m bench.replan.probe_blocks [--model pump] [--full] [--free]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import casadi as ca
import numpy as np

from bench.plans.scenarios import random_scenarios
from planner import Planner
from planner.compiled import codegen
from planner.compiled.solvers import CompiledProblem
from planner.model.environment import unit_vector
from planner.model.scenario import Scenario
from planner.ocp import blocks
from planner.ocp.values import scenario_values, shape_for, sweep_nodes
from planner.search.guess import envelope_guess

FUNCTIONS = ("nlp_g", "nlp_jac_g", "nlp_hess_l")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="immediate", choices=("immediate", "pump", "bucket"))
    parser.add_argument("--full", action="store_true", help="the full mesh, not the sweep's")
    parser.add_argument("--free", action="store_true", help="heading free (full mesh only)")
    parser.add_argument("--solves", type=int, default=40)
    args = parser.parse_args(argv)
    if args.free and not args.full:
        parser.error("--free needs --full: the sweep mesh holds the heading fixed")
    request = random_scenarios(1, args.model, 1)[0]
    scenario = Scenario.from_dict(request)
    nodes = scenario.nodes if args.full else sweep_nodes(scenario.nodes)
    os.environ["FIREDROP_SOLVER_CACHE"] = tempfile.mkdtemp()  # no library: the SX problem
    problem = CompiledProblem(shape_for(scenario, nodes, args.free))
    vm = ca.nlpsol("vm", "ipopt", problem.ocp.nlp, {"print_time": False})
    blocked = blocks.blocked_functions(problem.ocp, vm)
    options = {"ipopt": problem._ipopt, "print_time": False, "error_on_fail": False}
    solvers = {}
    for tag, replacements in (("casadi", {}), ("blocks", blocked)):
        os.environ["FIREDROP_SOLVER_CACHE"] = tempfile.mkdtemp()
        library = codegen.compile_library(vm, problem.key, replacements)
        print(f"{problem.key} with {tag}'s functions: {library.stat().st_size / 1e6:.2f} MB")
        solvers[tag] = ca.nlpsol(tag, "ipopt", str(library), options)
    # The heading the planner picks (on CasADi's VM), so that the probe solves a real drop.
    heading = Planner().plan(request).manoeuvre.heading_deg
    print(f"scenario 0 of seed 1 ({args.model}), heading {heading:.1f} deg")
    values = scenario_values(scenario, heading_xy=unit_vector(heading))
    lbx, ubx = problem.bounds(values)
    inputs = {
        "x0": np.clip(envelope_guess(problem, values, unit_vector(heading)), lbx, ubx),
        "p": values.pack(problem.shape),
        "lbx": lbx,
        "ubx": ubx,
        "lbg": problem.lbg,
        "ubg": problem.ubg,
    }
    wall = {tag: [] for tag in solvers}
    per_call = {tag: {name: [] for name in FUNCTIONS} for tag in solvers}
    result = {}
    for _ in range(args.solves):
        for tag, solver in solvers.items():
            started = time.perf_counter()
            result[tag] = solver(**inputs)
            wall[tag].append(time.perf_counter() - started)
            stats = solver.stats()
            for name in FUNCTIONS:
                calls = max(stats[f"n_call_{name}"], 1)
                per_call[tag][name].append(stats[f"t_wall_{name}"] / calls)
    print(
        "| functions | solve p50 ms | g / Jacobian / Hessian in IPOPT p50 us | iterations | cost |"
    )
    print("|---|---:|---:|---:|---:|")
    for tag, solver in solvers.items():
        calls = " / ".join(f"{np.median(per_call[tag][n]) * 1e6:.1f}" for n in FUNCTIONS)
        print(
            f"| {tag} | {np.median(wall[tag]) * 1e3:.2f} | {calls} "
            f"| {solver.stats()['iter_count']} | {float(result[tag]['f']):.10f} |"
        )
    ratio = np.median(wall["blocks"]) / np.median(wall["casadi"])
    print(f"solve time, blocks / CasADi's: {ratio:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
