"""Planner speed and robustness: cold plans, warm re-plans, the naive baseline.

One run on this machine prints one table:

    scenario class | cold p50/p95 ms | warm re-plan p50/p95 ms | naive p50 ms | speed-up | solved %

- cold: ``Planner.plan`` with the global heading search and verification, on
  solvers built once (the build is measured separately, in a new process).
- warm re-plan: from a plan, the state moved 0.1-0.5 s along it (and, in its
  own column, the wind changed by 0.5 m/s), ``Planner.replan``.
- naive: :mod:`bench.plans.naive` (Opti, MX, built per request, straight-line
  guess, IPOPT defaults), on every ``--naive-every``-th scenario, interleaved
  with the cold plans in the same process so that machine noise hits both.
- solved: of the feasible scenarios (a plan exists: ours, or any heading of a
  dense 10-degree fixed-heading sweep), those planned with a cost within 1 %
  of the sweep's best. Every failure is listed with its cause.
- library: the cold plan with the library of solved dives (the default) against
  today's full search (``Planner(library=False)``), interleaved per scenario in
  the same process: the library's hit rate (searches answered without the
  sweep, the conventional drop's included), NLP solves per plan (the plan's own
  search), cold p50 of both and the share of plans whose cost is within 0.1 %
  of the full search's (or better).

    .venv/bin/python -m bench.plans.bench_planner [--per-model 70] [--naive-every 3] [--seed 1]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from bench.plans.naive import solve_naive
from bench.plans.scenarios import paper_experiment, random_scenarios
from planner import Planner, ScenarioError
from planner.compiled.codegen import cache_dir
from planner.model.environment import unit_vector
from planner.model.feasibility import heading_problem
from planner.model.release import RELEASE_MODELS
from planner.model.scenario import Scenario
from planner.report.result import SolverFigures
from planner.search.attempts import ACCEPTED
from planner.search.fixed_heading import solve_fixed

SWEEP_STEP_DEG = 10

NO_RISK = {"samples": 0}
"""The risk settings of every benchmarked plan: off."""
NO_CONVENTIONAL = {"enabled": False}
"""The conventional drop of a benchmarked plan unless ``--conventional``: off, as the naive
baseline plans the dive alone (the conventional drop is a second heading search inside
the envelope, 2-3x a plan's time)."""


@dataclass
class ClassFigures:
    name: str
    cold_ms: list[float] = field(default_factory=list)
    warm_ms: list[float] = field(default_factory=list)
    wind_ms: list[float] = field(default_factory=list)
    naive_ms: list[float] = field(default_factory=list)
    paired: list[tuple[float, float]] = field(default_factory=list)  # (ours, naive) ms
    one_core: list[tuple[float, float]] = field(default_factory=list)  # (no helper, naive) ms
    feasible: int = 0
    solved: int = 0
    rejected: int = 0
    infeasible: int = 0
    failures: list[str] = field(default_factory=list)
    full_ms: list[float] = field(default_factory=list)  # today's planner, the library off
    solves: list[int] = field(default_factory=list)
    full_solves: list[int] = field(default_factory=list)
    iterations: list[int] = field(default_factory=list)  # IPOPT's, the plan's own search
    full_iterations: list[int] = field(default_factory=list)
    agree: int = 0  # costs within 0.1 % of the full search's, or better
    compared: int = 0
    queries: int = 0  # the library's searches and hits over the class
    hits: int = 0


def _sweep_best(planner: Planner, request: dict) -> float | None:
    """Best cost of a dense fixed-heading sweep (full mesh, no verification)."""
    scenario = Scenario.from_dict(request)
    best = None
    for heading in range(0, 360, SWEEP_STEP_DEG):
        if heading_problem(scenario, heading) is not None:
            continue
        fixed = Scenario.from_dict(
            {
                **request,
                "constraints": {
                    **request["constraints"],
                    "heading_deg": float(heading),
                    "heading_sector_deg": None,
                },
            }
        )
        attempt = solve_fixed(planner.problems, fixed, unit_vector(heading), SolverFigures())
        if attempt.raw.return_status in ACCEPTED and (best is None or attempt.raw.cost < best):
            best = attempt.raw.cost
    return best


def _state_after(plan: dict, seconds: float) -> dict:
    sample = min(plan["trajectory"], key=lambda s: abs(s["t_s"] - seconds))
    return {
        "position_m": sample["position_m"],
        "velocity_mps": sample["velocity_mps"],
        "pitch_rad": sample["pitch_rad"],
    }


def _against_full_search(full: Planner, request: dict, result, figures: ClassFigures) -> None:
    """Today's planner (the library off) on the same request: its time, solves and cost."""
    started = time.perf_counter()
    today = full.plan(request, max_wall_s=10.0)
    figures.full_ms.append((time.perf_counter() - started) * 1e3)
    figures.full_solves.append(today.solver.solves)
    figures.solves.append(result.solver.solves)
    figures.full_iterations.append(today.solver.iterations)
    figures.iterations.append(result.solver.iterations)
    if today.status == "optimal" and today.raw is not None:
        figures.compared += 1
        cost = result.raw.cost if result.status == "optimal" else float("inf")
        if cost <= today.raw.cost + 1e-3 * abs(today.raw.cost):
            figures.agree += 1


def _warm_replans(
    planner: Planner,
    plan: dict,
    request: dict,
    rng: np.random.Generator,
    figures: ClassFigures,
    i: int,
) -> None:
    """Warm re-plans along the plan, and with the wind 0.5 m/s stronger."""
    t_rel = plan["release"]["time_s"]
    shift = float(rng.uniform(0.1, 0.5))
    if shift >= 0.8 * t_rel:
        return
    state = _state_after(plan, shift)
    # A re-plan's wind is uniform (schemas.UniformWind): the request's profile field stays out.
    wind = {k: v for k, v in request["environment"]["wind"].items() if k != "profile"}
    stronger = {**wind, "speed_mps": wind["speed_mps"] + 0.5}
    for column, new_wind in ((figures.warm_ms, None), (figures.wind_ms, stronger)):
        started = time.perf_counter()
        try:
            again = planner.replan(plan, {"state": state, "wind": new_wind})
        except ScenarioError as exc:
            figures.failures.append(f"  replan rejected #{i}: {exc}")
            continue
        if again.status == "optimal":
            column.append((time.perf_counter() - started) * 1e3)
        else:
            figures.failures.append(f"  replan #{i}: {again.status}: {again.reason}")


def run_class(
    planner: Planner,
    one_core: Planner,
    name: str,
    requests: list[dict],
    naive_every: int,
    sweep: bool,
    rng: np.random.Generator,
    full: Planner | None = None,
    conventional: bool = False,
) -> ClassFigures:
    figures = ClassFigures(name)
    library = planner.library
    before = (library.figures.queries, library.figures.hits) if library else (0, 0)
    for i, asked in enumerate(requests):
        # The solver's speed, comparable with the figures before issue 17: no Monte Carlo
        # (bench.risk.bench_risk measures that).
        request = {**asked, "risk": NO_RISK}
        if not conventional:
            request["conventional"] = NO_CONVENTIONAL
        started = time.perf_counter()
        try:
            result = planner.plan(request, max_wall_s=10.0)
        except ScenarioError as exc:
            figures.rejected += 1
            figures.failures.append(f"  rejected #{i}: {exc}")
            continue
        cold_ms = (time.perf_counter() - started) * 1e3
        plan = result.to_dict()
        if full is not None:
            _against_full_search(full, request, result, figures)
        if naive_every and i % naive_every == 0:
            naive = solve_naive(request)
            figures.naive_ms.append(naive.wall_s * 1e3)
            figures.paired.append((cold_ms, naive.wall_s * 1e3))
            started = time.perf_counter()
            one_core.plan(request, max_wall_s=10.0)
            figures.one_core.append(((time.perf_counter() - started) * 1e3, naive.wall_s * 1e3))
        best = _sweep_best(planner, request) if sweep else None
        optimal = result.status == "optimal"
        if optimal or best is not None:
            figures.feasible += 1
        if not optimal:
            if best is None:
                figures.infeasible += 1
                figures.failures.append(f"  infeasible #{i} ({result.status}): {result.reason}")
            else:
                figures.failures.append(
                    f"  FAILED #{i}: {result.status} ({result.reason}) "
                    f"though a fixed heading reaches J = {best:.3f}"
                )
            continue
        figures.cold_ms.append(cold_ms)
        cost = plan["cost"]["total"]
        if best is None or cost <= best + 0.01 * abs(best) + 1e-9:
            figures.solved += 1
        else:
            figures.failures.append(
                f"  WRONG HEADING #{i}: J = {cost:.3f} at {plan['heading_deg']:.0f} deg, "
                f"the sweep reaches {best:.3f}"
            )
        _warm_replans(planner, plan, request, rng, figures, i)
    if library is not None:
        figures.queries = library.figures.queries - before[0]
        figures.hits = library.figures.hits - before[1]
    return figures


def first_plan_in_new_process() -> tuple[float, float]:
    """Seconds from a fresh interpreter's first import to its first plan, and the build."""
    code = (
        "import time; t0 = time.perf_counter()\n"
        "from planner import Planner\n"
        "p = Planner(); r = p.plan({'payload': {'mass_kg': 0.85}, 'risk': {'samples': 0}})\n"
        "print(time.perf_counter() - t0, p.build_s)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    total, build = (float(v) for v in out.stdout.split())
    return total, build


def compiled_solver_figures() -> str:
    """Build (VM) vs compile vs load (compiled), and solve time VM vs compiled, measured
    on the default immediate fixed-heading problem in a fresh cache directory."""
    import os
    import tempfile

    from planner.compiled.solvers import CompiledProblem
    from planner.ocp.values import scenario_values, shape_for
    from planner.search.guess import envelope_guess

    scenario = Scenario.from_dict({"payload": {"mass_kg": 0.85}})
    shape = shape_for(scenario, scenario.nodes, False)
    previous = os.environ.get("FIREDROP_SOLVER_CACHE")
    with tempfile.TemporaryDirectory() as cache:
        os.environ["FIREDROP_SOLVER_CACHE"] = cache
        try:
            started = time.perf_counter()
            vm = CompiledProblem(shape)
            build_s = time.perf_counter() - started
            started = time.perf_counter()
            compiled = CompiledProblem(shape)
            compiled.compile()
            compile_s = time.perf_counter() - started
            started = time.perf_counter()
            loaded = CompiledProblem(shape)
            load_s = time.perf_counter() - started
            assert loaded.library is not None
        finally:
            if previous is None:
                os.environ.pop("FIREDROP_SOLVER_CACHE", None)
            else:
                os.environ["FIREDROP_SOLVER_CACHE"] = previous
    values = scenario_values(scenario, heading_xy=(0.0, 1.0))
    guess = envelope_guess(vm, values, (0.0, 1.0))
    vm_ms, compiled_ms = [], []
    for _ in range(20):  # interleaved, so that noise hits both
        vm_ms.append(vm.solve(values, guess).wall_s * 1e3)
        compiled_ms.append(loaded.solve(values, guess).wall_s * 1e3)
    return (
        f"solver build (CasADi VM) {build_s:.2f} s; compile to C {compile_s:.1f} s (once, "
        f"cached); problem with the cached library {load_s:.2f} s; one solve: VM "
        f"{np.median(vm_ms):.1f} ms, compiled {np.median(compiled_ms):.1f} ms "
        f"(ratio {np.median(vm_ms) / np.median(compiled_ms):.2f})"
    )


def _p(values: list[float], q: float) -> str:
    return f"{np.percentile(values, q):7.1f}" if values else "      -"


def _report(planner: Planner, classes: list, solver_figures: str | None, start: tuple) -> None:
    """Print the figures: start-up, the per-class table, one core, and the failures."""
    total, build, warm_up = start
    print()
    print(
        f"first plan in a new process: {total:.2f} s (of which building solvers "
        f"{build:.2f} s); warm-up of every solver: {warm_up:.2f} s"
    )
    if solver_figures:
        print(solver_figures)
    compiled = sum(1 for _, problem in planner.problems.items() if problem.library is not None)
    print(
        f"solvers: {compiled} of {len(planner.problems)} problems on compiled C libraries "
        f"from {cache_dir()} (`firedrop compile-solvers`), the rest on CasADi's VM"
    )
    header = (
        "| scenario class     |  n  | cold p50 / p95 ms | warm re-plan p50 / p95 ms "
        "| wind +0.5 p50 ms | naive p50 ms | speed-up cold vs naive | solved % |"
    )
    print(header)
    print("|" + "|".join("-" * (len(c)) for c in header.split("|")[1:-1]) + "|")
    for c in classes:
        ratios = [naive / ours for ours, naive in c.paired]
        speedup = f"{np.median(ratios):6.1f}x" if ratios else "     -"
        solved = f"{100.0 * c.solved / c.feasible:6.1f}" if c.feasible else "     -"
        print(
            f"| {c.name:18s} | {len(c.cold_ms):3d} | {_p(c.cold_ms, 50)} / {_p(c.cold_ms, 95)} "
            f"  |    {_p(c.warm_ms, 50)} / {_p(c.warm_ms, 95)}      |    {_p(c.wind_ms, 50)}      "
            f"|   {_p(c.naive_ms, 50)}    |        {speedup}          |  {solved}  |"
        )
    print()
    print("One core (the planner without its helper process), on the plans the naive baseline ran:")
    for c in classes:
        if c.one_core:
            alone = [ours for ours, _ in c.one_core]
            ratio = np.median([naive / ours for ours, naive in c.one_core])
            print(
                f"  {c.name}: cold p50 {np.median(alone):.1f} ms, p95 "
                f"{np.percentile(alone, 95):.1f} ms, {ratio:.1f}x the naive baseline "
                f"(n={len(alone)})"
            )
    _library_report(planner, classes)
    print()
    immediate = next(c for c in classes if c.name == "random immediate")
    bucket = next(c for c in classes if c.name == "random bucket")
    if immediate.cold_ms and bucket.cold_ms:
        print(
            f"bucket / immediate cold p50: "
            f"{np.median(bucket.cold_ms) / np.median(immediate.cold_ms):.2f}"
        )
    for c in classes:
        print(
            f"{c.name}: {c.feasible} feasible, {c.solved} solved, {c.infeasible} infeasible "
            f"(reported with reasons), {c.rejected} rejected before solving"
        )
        for line in c.failures:
            print(line)


def _library_report(planner: Planner, classes: list[ClassFigures]) -> None:
    """The library's table: hit rate, solves per plan and cold p50, against the full search."""
    print()
    if planner.library is None:
        print("library: off (FIREDROP_LIBRARY=off or no data file): no comparison")
        return
    print("The library of solved dives against today's full search (library off), same run:")
    header = (
        "| scenario class     |  n  | library hits % | solves per plan, library / full "
        "| iterations per plan, library / full "
        "| cold p50 ms, library / full | speed-up | cost within 0.1 % |"
    )
    print(header)
    print("|" + "|".join("-" * (len(c)) for c in header.split("|")[1:-1]) + "|")
    for c in classes:
        if not c.full_ms:
            continue
        hits = f"{100.0 * c.hits / c.queries:6.1f}" if c.queries else "     -"
        ours = np.median(c.cold_ms) if c.cold_ms else float("nan")
        full = np.median(c.full_ms)
        agree = f"{c.agree} of {c.compared}"
        print(
            f"| {c.name:18s} | {len(c.full_ms):3d} |     {hits}     |"
            f"          {np.mean(c.solves):5.2f} / {np.mean(c.full_solves):5.2f}          |"
            f"       {np.mean(c.iterations):6.1f} / {np.mean(c.full_iterations):6.1f}      "
            "          |"
            f"       {ours:7.1f} / {full:7.1f}      |  {full / ours:5.2f}x | {agree:>17s} |"
        )
    misses = planner.library.figures.fallbacks
    print(f"library fallbacks to the sweep, by reason: {dict(misses) or 'none'}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--per-model", type=int, default=70, help="random scenarios per model")
    parser.add_argument("--naive-every", type=int, default=3)
    parser.add_argument("--paper-repeats", type=int, default=20)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--no-sweep", action="store_true", help="skip the 10-degree sweep")
    parser.add_argument(
        "--no-compile",
        action="store_true",
        help="skip the compiled-solver figures (compiling takes ~30 s)",
    )
    parser.add_argument(
        "--conventional",
        action="store_true",
        help="plan the conventional drop too (a request's default)",
    )
    args = parser.parse_args(argv)

    solver_figures = None if args.no_compile else compiled_solver_figures()
    total, build = first_plan_in_new_process()
    planner = Planner(library=True)
    warm_up = planner.warm_up()
    # The same planner without its helper process: what one core does.
    one_core = Planner(helper=False, library=True)
    one_core.warm_up()
    # Today's planner: the full heading search, the library off (the same helper process).
    full = Planner(library=False)
    full.warm_up()
    rng = np.random.default_rng(args.seed)
    classes = [
        run_class(
            planner,
            one_core,
            "paper experiment",
            [paper_experiment()] * args.paper_repeats,
            args.naive_every,
            sweep=False,
            rng=rng,
            full=full,
            conventional=args.conventional,
        )
    ]
    for model in RELEASE_MODELS:
        requests = random_scenarios(args.per_model, model, args.seed)
        classes.append(
            run_class(
                planner,
                one_core,
                f"random {model}",
                requests,
                args.naive_every,
                sweep=not args.no_sweep,
                rng=rng,
                full=full,
                conventional=args.conventional,
            )
        )

    print(f"every plan: risk off, conventional drop {'on' if args.conventional else 'off'}")
    _report(planner, classes, solver_figures, (total, build, warm_up))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
