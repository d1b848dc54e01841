"""Probe: IPOPT options (the linear solver too) on the library's cold starts or on warm
re-plans, one process.

Not part of ``make bench``: the measurement behind bench/README.md's "What the
starts' iterations cost" (stops 30 and 31). A planner plans ``--plans`` random
scenarios of one release model (seed 5) with the library and keeps every start it
solved from a neighbour's dive (the envelope guess's opinion left out); with
``--replans`` it keeps instead the warm solves of bench.replan.bench_replan's re-plans of
those plans (their guesses and multipliers). Each solve is then made again by one
IPOPT per arm, the arms taking turns on every solve, ``--repeats`` times over. It
prints, per arm, the p50 time of a solve, its iterations, the time per iteration,
the median ratio to the first arm (``shipped``: the IPOPT the planner solves these
with), the largest relative change of the cost and a least-squares split of a solve's
time into a fixed part and a part per iteration.

    .venv/bin/python -m bench.replan.probe_start_options [--model bucket] [--plans 12]
        [--repeats 3] [--replans] [--arm 'spral={"linear_solver": "spral"}'] ...

An arm is ``NAME=JSON``: IPOPT options added to the planner's own. SPRAL reads
OpenMP's variables: run it with ``OMP_NUM_THREADS=1 OMP_CANCELLATION=TRUE
OMP_PROC_BIND=TRUE``. ``python -m bench.replan.pardiso_shim`` prints the arm of MKL's
PARDISO.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from bench.plans.scenarios import random_scenarios
from bench.replan.bench_replan import cases
from planner import Planner, ScenarioError
from planner.compiled.solvers import CompiledProblem
from planner.library import start as library_start
from planner.library.start import LibrarySearch

PLAN_REQUEST = {"risk": {"samples": 0}, "conventional": {"enabled": False}}


@dataclass(frozen=True)
class Start:
    """One solve the planner made: its problem, solver variant, values, guess and duals."""

    problem: CompiledProblem
    variant: str | None
    values: dict[str, float]
    guess: np.ndarray
    fixed_tau: dict[str, float] | None = None
    lam_w: np.ndarray | None = None
    lam_g: np.ndarray | None = None


def captured_starts(model: str, plans: int) -> list[Start]:
    """Every start from a neighbour's dive that a library planner solved for ``plans``
    random scenarios of ``model`` (seed 5), with its problem and fixed durations."""
    starts: list[Start] = []
    solve_jobs = LibrarySearch._solve_jobs

    def keep(self, free, jobs, tau, deadline):
        starts.extend(
            Start(free, job.variant, job.values, job.guess, tau)
            for job in jobs
            if job.variant not in ("opinion", library_start.OPINION_VARIANT)
        )
        return solve_jobs(self, free, jobs, tau, deadline)

    library_start.LibrarySearch._solve_jobs = keep  # type: ignore[method-assign]
    try:
        planner = Planner(helper=False, library=True)
        planner.warm_up()
        for request in random_scenarios(plans, model, 5):
            planner.plan({**request, **PLAN_REQUEST})
    finally:
        library_start.LibrarySearch._solve_jobs = solve_jobs  # type: ignore[method-assign]
    return starts


def captured_replans(model: str, plans: int) -> list[Start]:
    """The warm solves of bench.replan.bench_replan's two re-plans of each of ``plans`` plans of
    ``model`` (its seed 1), with the shifted guesses and multipliers they started from."""
    replans: list[Start] = []
    solve = CompiledProblem.solve

    def keep(self, values, guess, **options):
        if options.get("variant") == "warm":
            replans.append(
                Start(
                    self,
                    "warm",
                    values,
                    np.array(guess),
                    options.get("fixed_tau"),
                    options.get("lam_w"),
                    options.get("lam_g"),
                )
            )
        return solve(self, values, guess, **options)

    planner = Planner(helper=False, library=True)
    chosen = cases(planner, plans, 1, 0, models=(model,))
    CompiledProblem.solve = keep  # type: ignore[method-assign]
    try:
        for case in chosen:
            try:
                planner.replan(case.plan, {"state": case.state, "wind": case.wind})
            except ScenarioError:
                continue
    finally:
        CompiledProblem.solve = solve  # type: ignore[method-assign]
    return replans


def solve_once(solver: ca.Function, start: Start) -> tuple[float, int, float]:
    """(ms, iterations, cost) of one start solved by ``solver``."""
    problem = start.problem
    lbx, ubx = problem.ocp.bounds(start.values, start.fixed_tau)
    duals = {"lam_x0": start.lam_w, "lam_g0": start.lam_g} if start.lam_w is not None else {}
    began = time.perf_counter()
    out = solver(
        x0=np.clip(start.guess, lbx, ubx),
        p=start.values.pack(problem.shape),
        lbx=lbx,
        ubx=ubx,
        lbg=problem.ocp.lbg,
        ubg=problem.ocp.ubg,
        **duals,
    )
    ms = (time.perf_counter() - began) * 1e3
    return ms, int(solver.stats()["iter_count"]), float(out["f"])


def fixed_and_per_iteration(found: list[tuple[float, int, float]]) -> tuple[float, float]:
    """Least squares of a solve's ms on its iterations: (fixed ms, ms an iteration)."""
    ms = np.array([r[0] for r in found])
    design = np.column_stack([np.ones(len(found)), [r[1] for r in found]])
    fixed, each = np.linalg.lstsq(design, ms, rcond=None)[0]
    return float(fixed), float(each)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="bucket", choices=("immediate", "pump", "bucket"))
    parser.add_argument("--plans", type=int, default=12)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--replans",
        action="store_true",
        help="the warm re-plans' solves instead of the library's starts",
    )
    parser.add_argument("--arm", action="append", default=[], metavar="NAME=JSON")
    args = parser.parse_args(argv)
    arms: dict[str, dict[str, Any]] = {"shipped": {}}
    for item in args.arm:
        name, _, options = item.partition("=")
        arms[name] = json.loads(options)
    capture = captured_replans if args.replans else captured_starts
    starts = capture(args.model, args.plans)
    if not starts:
        parser.error(f"no {args.model} plan gave a solve to probe: ask for more --plans")
    # One release model: every solve on this problem's shape and solver variant.
    problem, variant = starts[0].problem, starts[0].variant
    starts = [s for s in starts if s.problem.shape == problem.shape]
    shipped = problem._variant_options[variant] if variant else problem._ipopt
    if problem.library is None:
        parser.error(f"{problem.key} is not compiled: run `firedrop compile-solvers` first")
    solvers = {
        name: ca.nlpsol(
            f"arm{i}",
            "ipopt",
            str(problem.library),
            {
                "ipopt": {**shipped, **extra},
                "print_time": False,
                "calc_lam_p": False,
                "error_on_fail": False,
            },
        )
        for i, (name, extra) in enumerate(arms.items())
    }
    rows: dict[str, list[tuple[float, int, float]]] = {name: [] for name in arms}
    for _ in range(args.repeats):
        for start in starts:
            for name, solver in solvers.items():
                rows[name].append(solve_once(solver, start))
    what = "warm re-plans" if args.replans else "starts"
    print(f"{len(starts)} {what} of {args.model} x {args.repeats} on {problem.library.name}")
    base = rows["shipped"]
    for name, found in rows.items():
        ms = np.array([r[0] for r in found])
        iterations = np.array([r[1] for r in found])
        ratio = np.median(ms / np.array([r[0] for r in base]))
        pairs = zip(found, base, strict=True)
        change = max(abs(r[2] - b[2]) / max(abs(b[2]), 1e-9) for r, b in pairs)
        fixed, each = fixed_and_per_iteration(found)
        print(
            f"{name:>14}: p50 {np.median(ms):6.1f} ms, {iterations.mean():5.1f} iterations, "
            f"{ms.sum() / iterations.sum():.3f} ms each, ratio {ratio:.3f}, "
            f"cost changed by {change:.1e} at most; fit {fixed:.2f} ms + {each:.2f} ms "
            f"an iteration"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
