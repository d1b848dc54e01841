"""What a user gets by default, and what each default costs (issue 39's table).

For each release model (immediate, pump, bucket), ``--per-model`` seeded random
scenarios (:func:`bench.plans.scenarios.random_scenarios`), each planned by one warm
:class:`planner.Planner` in four forms, interleaved per scenario so that the
machine's noise hits every row alike:

- default: the request as the schema fills it (risk 500 samples, conventional drop on,
  the library of solved dives as the planner's default says);
- the same with the conventional drop's solve done here after the plan's risk, not
  handed to the helper process ahead of it (``Planner._offer`` off: before that change);
- risk off (``risk.samples`` 0);
- risk off, conventional off;
- risk off, conventional off, library off (``Planner(library=False)``: the full
  heading search, the cold start before the library).

and, on the first ``--naive`` scenarios of each model, the naive transcription
(:mod:`bench.plans.naive`, the dive alone: compared with the bare row). Printed: the
median (p50) and p90 ms per plan of each row, each row's ratio to the default row,
and the bare row's speed-up over the naive one (medians of the paired scenarios).

With ``--before``, instead, the risk-off and bare rows of the default planner with the
start's settings of before issue 39's solve pass (:data:`BEFORE`: every neighbour's start
refined, the opinion's 40 iterations, the conventional drop on the adaptive barrier) and
as shipped, in turns on each scenario in one process: the medians and the median of the
paired ratios (shipped over before), with the solves and iterations per plan.

    python -m bench.plans.bench_defaults [--per-model 8] [--naive 2] [--seed 11] [--before]
"""

from __future__ import annotations

import argparse
import copy
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from types import ModuleType

import numpy as np

import planner.library.start as library_start
import planner.search.basin as basin
from bench.plans.naive import solve_naive
from bench.plans.scenarios import random_scenarios
from planner import Planner
from planner.model.release import RELEASE_MODELS

ROWS = (
    "default",
    "default, conventional solved after the risk",
    "risk off",
    "risk off, conventional off",
    "risk off, conventional off, library off",
)


@dataclass
class ModelFigures:
    """The wall times (ms) of one release model's plans, per row, and the naive pairs."""

    ms: dict[str, list[float]] = field(default_factory=lambda: {row: [] for row in ROWS})
    naive: list[tuple[float, float]] = field(default_factory=list)  # (bare, naive) ms
    not_optimal: dict[str, int] = field(default_factory=lambda: {row: 0 for row in ROWS})
    omitted: dict[str, int] = field(default_factory=lambda: {row: 0 for row in ROWS})


def variant(request: dict, risk: bool, conventional: bool) -> dict:
    """``request`` with its Monte Carlo and conventional drop on or off."""
    out = copy.deepcopy(request)
    if not risk:
        out["risk"]["samples"] = 0
    if not conventional:
        out["conventional"]["enabled"] = False
    return out


def _timed(plan: Callable[[], object]) -> tuple[float, object]:
    started = time.perf_counter()
    result = plan()
    return (time.perf_counter() - started) * 1e3, result


def run_model(planners: dict[str, Planner], requests: list[dict], naive: int) -> ModelFigures:
    """Every row of every request, interleaved; the naive one on the first ``naive``."""
    figures = ModelFigures()
    forms = {  # row: (planner, risk, conventional, the conventional's solve handed ahead)
        ROWS[0]: ("library", True, True, True),
        ROWS[1]: ("library", True, True, False),
        ROWS[2]: ("library", False, True, True),
        ROWS[3]: ("library", False, False, True),
        ROWS[4]: ("full", False, False, True),
    }
    for i, request in enumerate(requests):
        for row, (which, risk, conventional, ahead) in forms.items():
            asked = variant(request, risk, conventional)
            # Planner._offer off: the conventional drop's solve after the plan's risk, here.
            setattr(Planner, "_offer", OFFER if ahead else _no_offer)  # noqa: B010
            ms, result = _timed(lambda a=asked, w=which: planners[w].plan(a, max_wall_s=10.0))
            setattr(Planner, "_offer", OFFER)  # noqa: B010
            figures.ms[row].append(ms)
            figures.not_optimal[row] += result.status != "optimal"  # type: ignore[attr-defined]
            figures.omitted[row] += bool(result.omitted)  # type: ignore[attr-defined]
        if i < naive:
            bare = figures.ms[ROWS[3]][-1]
            figures.naive.append((bare, solve_naive(variant(request, False, False)).wall_s * 1e3))
    return figures


OFFER = Planner._offer


def _no_offer(planner: Planner, *args: object) -> None:
    """Planner._offer that hands nothing ahead (the second row)."""


BEFORE: tuple[tuple[ModuleType, str, object], ...] = (
    (library_start, "SAME_BASIN_DEG", 0.0),
    (library_start, "OPINION_VARIANT", "opinion"),
    (basin, "FROM_SOLUTION", None),
)
"""(module, constant, value) of the settings before the solve pass (``--before``)."""


def _settings(before: bool, shipped: dict[tuple[ModuleType, str], object]) -> None:
    for module, name, value in BEFORE:
        setattr(module, name, value if before else shipped[(module, name)])


def run_before(planner: Planner, requests: list[dict]) -> dict[tuple[str, str], list]:
    """(row, arm) -> [(ms, solves, iterations)] of the risk-off and bare rows, the arms
    ("before", "shipped") in turns on every request."""
    shipped: dict[tuple[ModuleType, str], object] = {
        (module, name): getattr(module, name) for module, name, _ in BEFORE
    }
    out: dict[tuple[str, str], list] = {}
    try:
        for request in requests:
            for row, conventional in ((ROWS[2], True), (ROWS[3], False)):
                for arm in ("before", "shipped"):
                    _settings(arm == "before", shipped)
                    asked = variant(request, False, conventional)
                    ms, result = _timed(partial(planner.plan, asked, max_wall_s=10.0))
                    solver = result.solver  # type: ignore[attr-defined]
                    conv = result.conventional  # type: ignore[attr-defined]
                    extra = (conv.solver.solves, conv.solver.iterations) if conv else (0, 0)
                    figures = (ms, solver.solves + extra[0], solver.iterations + extra[1])
                    out.setdefault((row, arm), []).append(figures)
    finally:
        _settings(False, shipped)
    return out


def report_before(model: str, rows: dict[tuple[str, str], list]) -> None:
    """Per row and arm: p50 ms, solves and iterations per plan, the paired ratio."""
    print(f"\n{model}, before against shipped ({_load()})")
    print("| request | arm | p50 ms | solves | iterations | p50 of shipped / before |")
    print("|---|---|---:|---:|---:|---:|")
    for row in (ROWS[2], ROWS[3]):
        before = np.array(rows[(row, "before")], dtype=float)
        for arm in ("before", "shipped"):
            got = np.array(rows[(row, arm)], dtype=float)
            ratio = float(np.median(got[:, 0] / before[:, 0]))
            print(
                f"| {row} | {arm} | {np.median(got[:, 0]):.1f} | {got[:, 1].mean():.2f} "
                f"| {got[:, 2].mean():.1f} | {ratio:.3f} |"
            )


def _load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load {one:.2f} {five:.2f} {fifteen:.2f}"


def report(model: str, figures: ModelFigures) -> None:
    """One model's rows: p50 / p90 ms, ratio to the default's p50, the naive pairs."""
    default_p50 = float(np.median(figures.ms[ROWS[0]]))
    print(f"\n{model} ({len(figures.ms[ROWS[0]])} scenarios, {_load()})")
    print("| request | p50 ms | p90 ms | p50 / default | not optimal | with omissions |")
    print("|---|---:|---:|---:|---:|---:|")
    for row in ROWS:
        ms = figures.ms[row]
        p50, p90 = float(np.median(ms)), float(np.percentile(ms, 90))
        print(
            f"| {row} | {p50:.1f} | {p90:.1f} | {p50 / default_p50:.2f} "
            f"| {figures.not_optimal[row]} | {figures.omitted[row]} |"
        )
    if figures.naive:
        bare = np.array([b for b, _ in figures.naive])
        naive = np.array([n for _, n in figures.naive])
        print(
            f"naive transcription: p50 {np.median(naive):.0f} ms over {len(naive)} scenarios; "
            f"bare p50 on them {np.median(bare):.1f} ms: {np.median(naive / bare):.1f}x "
            f"(median of the pairs); default {np.median(naive) / default_p50:.1f}x"
        )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--per-model", type=int, default=8, help="random scenarios per model")
    parser.add_argument("--naive", type=int, default=2, help="naive solves per model")
    parser.add_argument("--seed", type=int, default=11)
    parser.add_argument("--models", nargs="*", default=list(RELEASE_MODELS))
    parser.add_argument("--before", action="store_true", help="before/shipped start settings")
    args = parser.parse_args(argv)
    print(f"start: {_load()}")
    if args.before:
        planner = Planner()
        planner.warm_up()
        for model in args.models:
            requests = random_scenarios(args.per_model, model, args.seed)
            run_before(planner, requests[:1])  # the first solves of each solver
            report_before(model, run_before(planner, requests))
        print(compiled_line("default", planner))
        print(f"\nend: {_load()}")
        return 0
    planners = {"library": Planner(), "full": Planner(library=False)}
    for planner in planners.values():
        planner.warm_up()
    library = planners["library"].library is not None
    print(f"library of solved dives in the default planner: {'on' if library else 'off'}")
    for model in args.models:
        requests = random_scenarios(args.per_model, model, args.seed)
        # One plan of each form first: a shape's first solves (variants, helper) are not
        # the figures.
        run_model(planners, requests[:1], 0)
        report(model, run_model(planners, requests, args.naive))
    for name, planner in planners.items():
        print(compiled_line(name, planner))
    print(f"\nend: {_load()}")
    return 0


def compiled_line(name: str, planner: Planner) -> str:
    """How many of ``planner``'s problems solved on compiled libraries: a stale cache (the
    maths changed since the last ``firedrop compile-solvers``) puts them on CasADi's VM,
    2-3x slower, and the figures above mean nothing then."""
    problems = list(planner.problems.items())
    compiled = sum(problem.library is not None for _, problem in problems)
    vm = sorted(problem.key for _, problem in problems if problem.library is None)
    shown = ", ".join(vm[:4]) + (" ..." if len(vm) > 4 else "")
    warning = f" (ON CASADI'S VM: {shown}; run firedrop compile-solvers)" if vm else ""
    return f"{name} planner: {compiled} of {len(problems)} problems on compiled libraries{warning}"


if __name__ == "__main__":
    raise SystemExit(main())
