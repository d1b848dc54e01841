"""Probe: IPOPT options (the linear solver too) on the library's cold starts, one process.

Not part of ``make bench``: the measurement behind bench/README.md's "What the
starts' iterations cost" (stop 30). A planner plans ``--plans`` random scenarios
of one release model (seed 5) with the library and keeps every start it solved
from a neighbour's dive (the envelope guess's opinion left out). Each start is
then solved again by one IPOPT per arm, the arms taking turns on every start,
``--repeats`` times over. It prints, per arm, the p50 time of a start, its
iterations, the time per iteration, the median ratio to the first arm (``shipped``:
the IPOPT the planner solves these starts with) and the largest relative change of the cost.

    .venv/bin/python -m bench.probe_start_options [--model bucket] [--plans 12]
        [--repeats 3] [--arm 'spral={"linear_solver": "spral"}'] ...

An arm is ``NAME=JSON``: IPOPT options added to the planner's own. SPRAL reads
OpenMP's variables: run it with ``OMP_NUM_THREADS=1 OMP_CANCELLATION=TRUE
OMP_PROC_BIND=TRUE``.
"""

from __future__ import annotations

import argparse
import json
import time
from typing import Any

import casadi as ca
import numpy as np

from bench.scenarios import random_scenarios
from planner import Planner
from planner.compiled.solvers import CompiledProblem
from planner.ocp.layout import pack_parameters
from planner.search import library_start
from planner.search.library_start import Job, LibrarySearch

Start = tuple[CompiledProblem, Job, dict[str, float] | None]


def captured_starts(model: str, plans: int) -> list[Start]:
    """Every start from a neighbour's dive that a library planner solved for ``plans``
    random scenarios of ``model`` (seed 5), with its problem and fixed durations."""
    starts: list[Start] = []
    solve_jobs = LibrarySearch._solve_jobs

    def keep(self, free, jobs, tau, deadline):
        starts.extend((free, job, tau) for job in jobs if job.variant != "opinion")
        return solve_jobs(self, free, jobs, tau, deadline)

    library_start.LibrarySearch._solve_jobs = keep  # type: ignore[method-assign]
    try:
        planner = Planner(helper=False, library=True)
        planner.warm_up()
        for request in random_scenarios(plans, model, 5):
            planner.plan({**request, "risk": {"samples": 0}, "conventional": {"enabled": False}})
    finally:
        library_start.LibrarySearch._solve_jobs = solve_jobs  # type: ignore[method-assign]
    return starts


def solve_once(solver: ca.Function, start: Start) -> tuple[float, int, float]:
    """(ms, iterations, cost) of one start solved by ``solver``."""
    problem, job, tau = start
    lbx, ubx = problem.ocp.bounds(job.values, tau)
    began = time.perf_counter()
    out = solver(
        x0=np.clip(job.guess, lbx, ubx),
        p=pack_parameters(job.values, problem.shape),
        lbx=lbx,
        ubx=ubx,
        lbg=problem.ocp.lbg,
        ubg=problem.ocp.ubg,
    )
    ms = (time.perf_counter() - began) * 1e3
    return ms, int(solver.stats()["iter_count"]), float(out["f"])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="bucket", choices=("immediate", "pump", "bucket"))
    parser.add_argument("--plans", type=int, default=12)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--arm", action="append", default=[], metavar="NAME=JSON")
    args = parser.parse_args(argv)
    arms: dict[str, dict[str, Any]] = {"shipped": {}}
    for item in args.arm:
        name, _, options = item.partition("=")
        arms[name] = json.loads(options)
    starts = captured_starts(args.model, args.plans)
    problem, job, _ = starts[0]  # one release model: every start on this problem and solver
    shipped = problem._variant_options[job.variant] if job.variant else problem._ipopt
    if problem.library is None:
        parser.error(f"{problem.key} is not compiled: run `firedrop compile-solvers` first")
    solvers = {
        name: ca.nlpsol(
            f"arm{i}",
            "ipopt",
            str(problem.library),
            {"ipopt": {**shipped, **extra}, "print_time": False, "calc_lam_p": False,
             "error_on_fail": False},
        )
        for i, (name, extra) in enumerate(arms.items())
    }
    rows: dict[str, list[tuple[float, int, float]]] = {name: [] for name in arms}
    for _ in range(args.repeats):
        for start in starts:
            for name, solver in solvers.items():
                rows[name].append(solve_once(solver, start))
    print(f"{len(starts)} starts of {args.model} x {args.repeats} on {problem.library.name}")
    base = rows["shipped"]
    for name, found in rows.items():
        ms = np.array([r[0] for r in found])
        iterations = np.array([r[1] for r in found])
        ratio = np.median(ms / np.array([r[0] for r in base]))
        pairs = zip(found, base, strict=True)
        change = max(abs(r[2] - b[2]) / max(abs(b[2]), 1e-9) for r, b in pairs)
        print(f"{name:>14}: p50 {np.median(ms):6.1f} ms, {iterations.mean():5.1f} iterations, "
              f"{ms.sum() / iterations.sum():.3f} ms each, ratio {ratio:.3f}, "
              f"cost changed by {change:.1e} at most")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
