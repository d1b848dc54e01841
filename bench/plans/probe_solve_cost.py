"""Issue 39: what one fixed-heading solve costs, and where its time goes, on any commit.

Not in ``make bench``. For the paper's experiment (heading 0) and one random scenario
of each release model (seed 1, :data:`SCENARIO_INDEX`, at the heading main's planner
chose), it
builds the requested mesh's problem, solves it cold from the envelope guess (and once
warm from its own solution, as a re-plan does) and prints per problem: the NLP's size
(variables, parameters, constraints, nonzeros of the constraint Jacobian and of the
Lagrangian's Hessian as the loaded solver evaluates them, rows and Jacobian nonzeros
per constraint group), IPOPT's iterations, ms a solve and ms an iteration (medians),
CasADi's split of the solve (function evaluations: g, its Jacobian, the Hessian, f and
its gradient) and IPOPT's own timing statistics (``timing_statistics yes``, CPU: the
whole algorithm, the primal-dual system, the function evaluations). With ``plan`` it
also times the paper's ``Planner.plan`` (risk and the conventional drop off) and a warm
re-plan 0.3 s along it, each split into the time inside ``CompiledProblem.solve`` and
the rest.

It uses only what every commit since 2026-12-21 has (``Planner().problems``, the names
``planner.search.fixed_heading`` imports), so it runs on an old commit's worktree too:

    PYTHONPATH=/work/wt-old python bench/plans/probe_solve_cost.py --json out.json
    python -m bench.plans.probe_solve_cost --commits main=/work/wt-bisect,old=/work/wt-old

With ``--commits`` it runs one process per worktree per round, in turns (``--rounds``),
so that the machine's noise falls on every commit alike, and prints one table; a
worktree may name its solver cache (``name=worktree@cache``).
``--compile`` compiles a problem whose library is not cached (a minute or two each).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

HEADINGS_DEG = {"paper": 0.0, "immediate": 271.0, "pump": 308.0, "bucket": 293.0}
"""The heading of each probed problem: the paper's, and for the random scenarios the one
main's planner chose on 2026-12-25 (270.96, 308.00, 292.88 degrees)."""
SCENARIO_INDEX = {"immediate": 0, "pump": 0, "bucket": 1}
"""Which of ``random_scenarios(..., seed=1)`` each model's probe solves: the first, but
the bucket's second (its first does not solve from the envelope guess at its heading)."""
SPLIT_KEYS = {
    "g": "t_wall_nlp_g",
    "jac_g": "t_wall_nlp_jac_g",
    "hess_l": "t_wall_nlp_hess_l",
    "f+grad_f": ("t_wall_nlp_f", "t_wall_nlp_grad_f"),
}
TIMING_LINES = {
    "pd_system": "PDSystemSolverTotal",
    "factor": "LinearSystemFactorization",
    "symbolic": "LinearSystemSymbolicFactorization",
    "backsolve": "LinearSystemBackSolve",
    "overall": "OverallAlgorithm",
    "functions": "Function Evaluations",
}


def _requests() -> dict[str, dict]:
    try:
        from bench.plans.scenarios import paper_experiment, random_scenarios
    except ImportError:  # before bench/plans/ (2026-12-21)
        from bench.scenarios import paper_experiment, random_scenarios  # type: ignore
    out = {"paper": paper_experiment()}
    for model, index in SCENARIO_INDEX.items():
        out[model] = random_scenarios(index + 1, model, 1)[index]
    return out


class _Recording:
    """A buffered solver that keeps its last call's statistics.

    A solver's buffer sums its timing statistics over its calls: each call's are the
    difference from the call before."""

    def __init__(self, inner: Any) -> None:
        self.inner, self.function = inner, inner.function
        self.last: dict[str, float] = {}
        self._sums: dict[str, float] = {}

    def __call__(self, **inputs: Any) -> Any:
        out, stats = self.inner(**inputs)
        sums = {k: float(v) for k, v in stats.items() if k.startswith(("t_wall", "n_call"))}
        self.last = {k: v - self._sums.get(k, 0.0) for k, v in sums.items()}
        self._sums = sums
        return out, stats


def _sizes(problem: Any) -> dict[str, Any]:
    solver = problem.solver
    jac = solver.get_function("nlp_jac_g").sparsity_out(1)
    hess = solver.get_function("nlp_hess_l").sparsity_out(0)
    rows = jac.row()
    per_row = [0] * jac.size1()
    for r in rows:
        per_row[r] += 1
    groups = {
        name: [where.stop - where.start, sum(per_row[where])]
        for name, where in problem.g_slices.items()
        if where.stop > where.start
    }
    nlp = problem.ocp.nlp
    return {
        "x": nlp["x"].numel(),
        "p": nlp["p"].numel(),
        "g": nlp["g"].numel(),
        "jac_nnz": jac.nnz(),
        "hess_nnz": hess.nnz(),
        "groups": groups,
        "library": problem.library is not None,
    }


def _timing_statistics(problem: Any, values: Any, guess: Any, tau: Any) -> dict[str, float]:
    """IPOPT's own timing statistics of one cold solve (its summary written to a file)."""
    from planner.search import fixed_heading as fh

    with tempfile.TemporaryDirectory() as work:
        path = Path(work) / "ipopt.out"
        options = {
            **problem._ipopt,
            "timing_statistics": "yes",
            "print_timing_statistics": "yes",
            "output_file": str(path),
            "file_print_level": 3,
        }
        saved = problem._solvers[None]
        problem._solvers[None] = type(saved.inner)(problem._nlpsol(options))  # a BufferedSolver
        try:
            for _ in range(2):  # the second solve's statistics: the first loads MUMPS
                fh.first_success(problem, values, [guess], _figures(), tau)
        finally:
            problem._solvers[None] = saved
        text = path.read_text()
    text = text[text.rfind("Timing Statistics") :]
    out = {}
    for key, label in TIMING_LINES.items():
        found = re.search(re.escape(label) + r"\.*:\s*([0-9.eE+-]+).*?wall:\s*([0-9.eE+-]+)", text)
        out[key] = float(found.group(2)) * 1e3 if found else math.nan
        out[key + "_cpu"] = float(found.group(1)) * 1e3 if found else math.nan
    return out


def _figures() -> Any:
    from planner.report.result import SolverFigures

    return SolverFigures()


def probe_one(planner: Any, name: str, request: dict, repeats: int, compile_: bool) -> dict:
    from planner.model.environment import unit_vector
    from planner.model.scenario import Scenario
    from planner.search import fixed_heading as fh

    scenario = Scenario.from_dict(request)
    heading = unit_vector(HEADINGS_DEG[name])
    problem = planner.problems.requested(scenario, False)
    if compile_ and problem.library is None:
        problem.compile()
    values = fh.scenario_values(scenario, heading_xy=heading)
    tau = fh.fixed_durations(scenario)
    guess = fh.envelope_guess(problem, values, heading)
    if not isinstance(problem._solvers[None], _Recording):  # the paper's is immediate's too
        problem._solvers[None] = _Recording(problem._solvers[None])
    recording = problem._solvers[None]
    cold, splits = [], []
    raw = None
    for _ in range(repeats):
        raw = fh.first_success(problem, values, [guess], _figures(), tau)
        cold.append(raw.wall_s * 1e3)
        splits.append({k: _stat_ms(recording.last, v) for k, v in SPLIT_KEYS.items()})
    assert raw is not None
    warm = []
    for _ in range(repeats):
        again = problem.solve(
            values, raw.w, fixed_tau=tau, lam_w=raw.lam_w, lam_g=raw.lam_g, variant="warm"
        )
        warm.append((again.wall_s * 1e3, again.iterations))
    ipopt = _timing_statistics(problem, values, guess, tau)
    node = getattr(problem.shape, "release_node", None)
    release = raw.parts["X"][node] if node is not None else None
    return {
        "problem": problem.key,
        **_sizes(problem),
        "status": raw.return_status,
        "iterations": raw.iterations,
        "cost": raw.cost,
        "t_f": float(sum(raw.parts["tau"])),
        "release": None if release is None else [float(v) for v in release[:4]],
        "cold_ms": cold,
        "split_ms": {k: statistics.median(s[k] for s in splits) for k in SPLIT_KEYS},
        "warm_ms": [w for w, _ in warm],
        "warm_iterations": warm[0][1],
        "ipopt_ms": ipopt,
    }


def _stat_ms(stats: dict, key: str | tuple[str, ...]) -> float:
    keys = (key,) if isinstance(key, str) else key
    return sum(float(stats.get(k, 0.0)) for k in keys) * 1e3


def probe_plan(planner: Any, request: dict, repeats: int) -> dict:
    """``Planner.plan`` of the paper's request (risk off, conventional drop off, as
    bench_planner's paper row): ms a plan, and of it in ``CompiledProblem.solve``."""
    from planner.compiled.solvers import CompiledProblem

    solve = CompiledProblem.solve
    in_solve = []

    def timed(self: Any, *args: Any, **kwargs: Any) -> Any:
        started = time.perf_counter()
        try:
            return solve(self, *args, **kwargs)
        finally:
            in_solve[-1] += time.perf_counter() - started

    request = {**request, "risk": {"samples": 0}, "conventional": {"enabled": False}}
    planner.plan(request, max_wall_s=10.0)  # the re-flight's and the report's first calls
    CompiledProblem.solve = timed  # type: ignore[method-assign]
    plans = []
    try:
        for _ in range(repeats):
            in_solve.append(0.0)
            started = time.perf_counter()
            result = planner.plan(request, max_wall_s=10.0)
            plans.append((time.perf_counter() - started) * 1e3)
        plan = result.to_dict()
        replans = []
        for _ in range(repeats):
            in_solve.append(0.0)
            started = time.perf_counter()
            _replan(planner, plan, _state_after(plan, 0.3))
            replans.append((time.perf_counter() - started) * 1e3)
    finally:
        CompiledProblem.solve = solve  # type: ignore[method-assign]
    return {
        "plan_ms": plans,
        "solve_ms": [t * 1e3 for t in in_solve[:repeats]],
        "replan_ms": replans,
        "replan_solve_ms": [t * 1e3 for t in in_solve[repeats:]],
        "solves": result.solver.solves,
        "status": result.status,
    }


def _state_after(plan: dict, seconds: float) -> dict:
    """The plan's state ``seconds`` in (bench_planner's warm re-plan; a copy, not an import:
    the probe runs in old commits' worktrees, where bench_planner sits elsewhere)."""
    sample = min(plan["trajectory"], key=lambda s: abs(s["t_s"] - seconds))
    return {
        "position_m": sample["position_m"],
        "velocity_mps": sample["velocity_mps"],
        "pitch_rad": sample["pitch_rad"],
    }


def _replan(planner: Any, plan: dict, state: dict) -> Any:
    """``Planner.replan`` from ``state``, the wind unchanged: (plan, request) today,
    (plan, state, wind=) before the re-plan request (2026-12-21)."""
    import inspect

    if "state" in inspect.signature(planner.replan).parameters:
        return planner.replan(plan, state, wind=None)
    return planner.replan(plan, {"state": state, "wind": None})


def probe(repeats: int, compile_: bool, only: list[str] | None) -> dict:
    from planner import Planner

    planner = Planner()
    out: dict[str, Any] = {}
    if not only or "plan" in only:
        out["plan"] = probe_plan(planner, _requests()["paper"], repeats)
    for name, request in _requests().items():
        if (only and name not in only) or (not only and name == "plan"):
            continue
        out[name] = probe_one(planner, name, request, repeats, compile_)
    return out


def _run_commit(path: str, repeats: int, only: list[str] | None) -> dict:
    with tempfile.NamedTemporaryFile(suffix=".json") as handle:
        command = [sys.executable, __file__, "--repeats", str(repeats), "--json", handle.name]
        if only:
            command += ["--only", ",".join(only)]
        path, _, cache = path.partition("@")  # worktree[@solver cache directory]
        env = {**os.environ, "PYTHONPATH": path}
        if cache:
            env["FIREDROP_SOLVER_CACHE"] = cache
        subprocess.run(command, cwd=path, env=env, check=True)
        return json.loads(Path(handle.name).read_text())


def _merge(rounds: list[dict]) -> dict:
    """One commit's rounds as one: all solves' times, and each round's cold median (the
    machine here runs in two states about 1.5x apart: the best round's is the quiet one)."""
    merged = rounds[0]
    if "plan" in merged:
        for later in rounds[1:]:
            for key in ("plan_ms", "solve_ms", "replan_ms", "replan_solve_ms"):
                merged["plan"][key] = merged["plan"][key] + later["plan"][key]
    for name in merged:
        if name == "plan":
            continue
        merged[name]["round_p50"] = [statistics.median(r[name]["cold_ms"]) for r in rounds]
    for later in rounds[1:]:
        for name, figures in later.items():
            if name == "plan":
                continue
            for key in ("cold_ms", "warm_ms"):
                merged[name][key] = merged[name][key] + figures[key]
    return merged


def print_table(results: dict[str, dict]) -> None:
    print(
        "| commit | problem | lib | x / p / g | jac nnz | hess nnz | it | cold p50 ms | ms/it "
        "| best round p50 | g / jac / hess / f ms | IPOPT cpu: all, PD system, functions ms "
        "| warm p50 ms (it) |"
    )
    print("|" + "---|" * 13)
    for commit, by_problem in results.items():
        for name, r in by_problem.items():
            if name == "plan":
                continue
            s, i = r["split_ms"], r["ipopt_ms"]
            cold = statistics.median(r["cold_ms"])
            print(
                f"| {commit} | {name} | {'C' if r['library'] else 'VM'} | {r['x']} / {r['p']} / "
                f"{r['g']} | {r['jac_nnz']} | {r['hess_nnz']} | {r['iterations']} | {cold:.1f} "
                f"| {cold / max(r['iterations'], 1):.2f} | {min(r.get('round_p50', [cold])):.1f} "
                f"| {s['g']:.1f} / {s['jac_g']:.1f} / {s['hess_l']:.1f} / {s['f+grad_f']:.1f} "
                f"| {i['overall_cpu']:.0f}, {i['pd_system_cpu']:.0f}, {i['functions_cpu']:.0f} | "
                f"{statistics.median(r['warm_ms']):.1f} ({r['warm_iterations']}) |"
            )


def print_plans(results: dict[str, dict]) -> None:
    """The paper's ``Planner.plan``: p50 and best of a plan, of it in the solves, the rest."""
    print(
        "\n| commit | paper plan p50 / min ms | in solve p50 ms | the rest p50 ms | solves "
        "| warm re-plan p50 / min ms | in solve p50 ms |"
    )
    print("|---|---|---|---|---|---|---|")
    for commit, by_problem in results.items():
        r = by_problem.get("plan")
        if r is None:
            continue
        rest = [a - b for a, b in zip(r["plan_ms"], r["solve_ms"], strict=True)]
        print(
            f"| {commit} | {statistics.median(r['plan_ms']):.1f} / {min(r['plan_ms']):.1f} "
            f"| {statistics.median(r['solve_ms']):.1f} | {statistics.median(rest):.1f} "
            f"| {r['solves']} | {statistics.median(r['replan_ms']):.1f} / "
            f"{min(r['replan_ms']):.1f} | {statistics.median(r['replan_solve_ms']):.1f} |"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7, help="solves per problem a round")
    parser.add_argument("--json", help="write this process's figures here")
    parser.add_argument("--compile", action="store_true", help="compile uncached problems")
    parser.add_argument("--only", help="comma-separated: plan, paper, immediate, pump, bucket")
    parser.add_argument("--commits", help="name=worktree[@solver cache],...: run each in turns")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--groups", action="store_true", help="print rows per group")
    args = parser.parse_args()
    only = args.only.split(",") if args.only else None
    if args.commits:
        pairs = [item.split("=", 1) for item in args.commits.split(",")]
        rounds: dict[str, list[dict]] = {name: [] for name, _ in pairs}
        for _ in range(args.rounds):
            for name, path in pairs:
                rounds[name].append(_run_commit(path, args.repeats, only))
        if args.json:  # every round, before they are merged
            Path(args.json).write_text(json.dumps(rounds))
        results = {name: _merge(found) for name, found in rounds.items()}
        print(f"# {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, load {os.getloadavg()}")
        print_table(results)
        print_plans(results)
        if args.groups:
            for name, by_problem in results.items():
                for problem, r in by_problem.items():
                    if problem == "plan":
                        continue
                    print(name, problem, r["groups"], r["cost"], r["t_f"])
        return
    results = probe(args.repeats, args.compile, only)
    if args.json:
        Path(args.json).write_text(json.dumps(results))
    else:
        print_table({"here": results})
        print_plans({"here": results})
        for problem, r in results.items():
            if problem == "plan":
                continue
            print(problem, r["groups"], r["status"], r["cost"], r["t_f"], r["release"])


if __name__ == "__main__":
    main()
