"""Risk Monte Carlo speed: vectorised over samples against a plain Python loop over them.

The paper's experiment (Planner().plan, heading 0), the default uncertainty
model. Timed in this process, median (p50) of ``--repeats`` runs:

- open loop, ``--open-samples`` samples (1000): draws, the planned controls
  flown with their stuck-payload twins, the landings and the figures;
- closed loop, ``--closed-samples`` samples (200): draws, the tracker's design
  (nominal flight, linearisation, Riccati), the flights with both triggers
  and the stuck twins, the landings and the figures.

The baseline flies the same draws one sample at a time in a Python loop
(the same code on arrays of one column; the tracker designed once, outside
the loop) for ``--baseline-repeats`` runs; the two must agree to rounding,
which the table shows. The issue's targets are 50 ms (open, 1000) and 300 ms
(closed, 200) on this 2-core machine; nothing here is asserted.

Then (issue 39) the compiled step loop against the numpy reference in this process:
a plan's default risk (assess_scenario, schemas.DEFAULT_RISK_SAMPLES) per release
model, the two engines interleaved run by run (FIREDROP_MC_ENGINE), medians, the ratio,
the largest relative difference of the figures, and the first-call cost of the kernels
(loaded from numba's cache, or compiled when it has none); then whole default plans
(risk on, the conventional drop on) of ``--scenarios`` random scenarios per model
(bench.plans.scenarios, ``--seed``), each planned with either engine in turn by one warm
planner. ``--engines`` prints that part alone.

``--fixed-costs`` prints that part alone instead: a plan's assessment (and the plan's
finiteness check of it) with the fixed costs of issue 39's third pass in their main
forms and in this branch's, interleaved run by run (:mod:`bench.risk.risk_fixed_costs`).

    .venv/bin/python -m bench.risk.bench_risk [--repeats 15] [--baseline-repeats 2] [--engines]
        [--scenarios 4] [--fixed-costs]
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time
from dataclasses import replace
from typing import Any

import numba
import numpy as np

from bench.plans.scenarios import random_scenarios
from bench.risk import risk_fixed_costs as fixed_costs
from planner import Planner
from planner.model.scenario import RiskSettings
from planner.risk import TrackerWeights, Uncertainty, assess_scenario
from planner.risk import compiled as compiled_monte_carlo
from planner.risk.assess import outcome_figures
from planner.risk.montecarlo import (
    closed_loop_outcomes,
    draw_samples,
    monte_carlo,
    nominal_tracking,
    open_loop_outcomes,
)
from schemas import DEFAULT_RISK_SAMPLES

PAPER = {"payload": {"mass_kg": 0.85}, "constraints": {"heading_deg": 0.0}}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--open-samples", type=int, default=1000)
    parser.add_argument("--closed-samples", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--baseline-repeats", type=int, default=2)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--engines", action="store_true", help="compiled vs numpy only")
    parser.add_argument("--scenarios", type=int, default=4, help="default plans per model")
    parser.add_argument(
        "--fixed-costs", action="store_true", help="the assessment's fixed costs, before/after"
    )
    args = parser.parse_args(argv)
    if args.engines:
        _engines(args)
        return 0
    if args.fixed_costs:
        fixed_costs.compare(PLAN_RELEASES, _risk_plan, args.repeats)
        return 0
    plan = Planner().plan(PAPER).manoeuvre
    assert plan is not None
    u = Uncertainty()
    rows = [
        _open_loop(plan, u, args),
        _closed_loop(plan, u, args),
    ]
    print(f"{'case':<24} {'vectorised p50':>15} {'loop p50':>10} {'ratio':>7} {'max |diff| m':>13}")
    for name, fast, slow, diff in rows:
        print(f"{name:<24} {fast:>12.1f} ms {slow:>7.0f} ms {slow / fast:>6.0f}x {diff:>13.1e}")
    _plan_risk(args)
    _engines(args)
    return 0


def _engines(args) -> None:
    """The compiled loop against the numpy reference: a plan's default risk per model."""
    first = compiled_monte_carlo.warm_up()
    print(f"\ncompiled vs numpy, a plan's risk ({DEFAULT_RISK_SAMPLES} samples), kernels' first")
    print(f"call {first * 1e3:.0f} ms (cache at {numba.config.CACHE_DIR or 'the package'})")
    head = ("model", "numpy p50", "compiled p50", "ratio", "max rel diff")
    print(f"  {head[0]:<10} {head[1]:>10} {head[2]:>13} {head[3]:>6} {head[4]:>13}")
    planner = Planner()
    for name, release in PLAN_RELEASES.items():
        plan = _risk_plan(planner, release)
        times: dict[str, list[float]] = {"numpy": [], "compiled": []}
        figures: dict[str, Any] = {}
        for _ in range(args.repeats):
            for engine in times:
                os.environ[compiled_monte_carlo.ENGINE_ENV] = engine
                started = time.perf_counter()
                figures[engine] = assess_scenario(plan)
                times[engine].append((time.perf_counter() - started) * 1e3)
        os.environ.pop(compiled_monte_carlo.ENGINE_ENV)
        slow, fast = (statistics.median(times[e]) for e in ("numpy", "compiled"))
        diff = _largest_difference(figures["numpy"], figures["compiled"])
        print(f"  {name:<10} {slow:>7.1f} ms {fast:>10.1f} ms {slow / fast:>5.1f}x {diff:>13.1e}")
    _default_plans(planner, args)


def _default_plans(planner: Planner, args) -> None:
    """Whole default plans (risk on, conventional drop on) of ``--scenarios`` random
    scenarios per model, each planned with either engine in turn (one warm planner)."""
    print(f"\ndefault plans (risk on), {args.scenarios} random scenarios a model, engines in turn")
    print(f"  {'model':<10} {'numpy p50':>10} {'compiled p50':>13} {'ratio':>6} {'optimal':>8}")
    for name in PLAN_RELEASES:
        requests = random_scenarios(args.scenarios + 1, name, args.seed)
        planner.plan(requests[0], max_wall_s=10.0)  # this model's problems built
        times: dict[str, list[float]] = {"numpy": [], "compiled": []}
        optimal = 0
        for request in requests[1:]:
            for engine in times:
                os.environ[compiled_monte_carlo.ENGINE_ENV] = engine
                started = time.perf_counter()
                result = planner.plan(request, max_wall_s=10.0)
                times[engine].append((time.perf_counter() - started) * 1e3)
                optimal += result.status == "optimal"
        os.environ.pop(compiled_monte_carlo.ENGINE_ENV)
        slow, fast = (statistics.median(times[e]) for e in ("numpy", "compiled"))
        count = f"{optimal}/{2 * args.scenarios}"
        print(f"  {name:<10} {slow:>7.0f} ms {fast:>10.0f} ms {slow / fast:>5.2f}x {count:>8}")


def _risk_plan(planner: Planner, release: dict):
    payload = {"mass_kg": 0.85, "release": release}
    result = planner.plan({**PAPER, "payload": payload, "risk": {"samples": 0}})
    assert result.manoeuvre is not None, result.reason
    asked = replace(result.manoeuvre.scenario, risk=RiskSettings(DEFAULT_RISK_SAMPLES))
    return replace(result.manoeuvre, scenario=asked)


def _largest_difference(a: Any, b: Any, key: str = "") -> float:
    """The largest |a - b| / max(|a|, 1) over the figures' numbers (wall_ms aside)."""
    if isinstance(a, dict):
        return max((_largest_difference(a[k], b[k], k) for k in a if k != "wall_ms"), default=0.0)
    if isinstance(a, list):
        return max((_largest_difference(x, y) for x, y in zip(a, b, strict=True)), default=0.0)
    if isinstance(a, float) and math.isfinite(a):
        return abs(a - b) / max(abs(a), 1.0)
    return 0.0 if a == b or (a != a and b != b) else math.inf


PLAN_RELEASES = {
    "immediate": {"model": "immediate"},
    "pump": {"model": "pump"},
    "bucket": {"model": "bucket"},
}


def _plan_risk(args) -> None:
    """What a plan's risk costs as the planner computes it (request.risk by default:
    schemas.DEFAULT_RISK_SAMPLES, open and closed loop, both triggers), per release model."""
    planner = Planner()
    print(f"\na plan's risk, {DEFAULT_RISK_SAMPLES} samples (assess_scenario), p50 / max")
    for name, release in PLAN_RELEASES.items():
        plan = _risk_plan(planner, release)
        times = []
        for _ in range(args.repeats):
            started = time.perf_counter()
            assess_scenario(plan)
            times.append((time.perf_counter() - started) * 1e3)
        print(f"  {name:<10} {statistics.median(times):7.0f} ms {max(times):7.0f} ms")


def _open_loop(plan, u: Uncertainty, args) -> tuple[str, float, float, float]:
    n = args.open_samples

    def vectorised():
        result = monte_carlo(plan, u, n, args.seed, closed_loop=False)
        outcome_figures(result.open_loop, result.min_clearance_m, result.gradual)
        return result.open_loop.along

    def loop():
        draws = draw_samples(plan, u, n, np.random.default_rng(args.seed), navigation=False)
        return np.concatenate([open_loop_outcomes(plan, draws.take(i), u).along for i in range(n)])

    return _compare(f"open loop, {n}", vectorised, loop, args)


def _closed_loop(plan, u: Uncertainty, args) -> tuple[str, float, float, float]:
    n = args.closed_samples

    def vectorised():
        draws = draw_samples(plan, u, n, np.random.default_rng(args.seed))
        tracking = nominal_tracking(plan, TrackerWeights())
        impact, timed = closed_loop_outcomes(plan, draws, u, tracking)
        return np.concatenate([impact.along, timed.along])

    def loop():
        draws = draw_samples(plan, u, n, np.random.default_rng(args.seed))
        tracking = nominal_tracking(plan, TrackerWeights())
        pairs = [closed_loop_outcomes(plan, draws.take(i), u, tracking) for i in range(n)]
        impact = np.concatenate([p[0].along for p in pairs])
        timed = np.concatenate([p[1].along for p in pairs])
        return np.concatenate([impact, timed])

    return _compare(f"closed loop, {n}", vectorised, loop, args)


def _compare(name: str, vectorised, loop, args) -> tuple[str, float, float, float]:
    fast_result = vectorised()  # warm caches (imports, the first allocations)
    fast = statistics.median(_time(vectorised) for _ in range(args.repeats))
    slow_result = loop()
    slow = statistics.median(_time(loop) for _ in range(args.baseline_repeats))
    return name, fast, slow, float(np.abs(fast_result - slow_result).max())


def _time(run) -> float:
    started = time.perf_counter()
    run()
    return (time.perf_counter() - started) * 1e3


if __name__ == "__main__":
    raise SystemExit(main())
