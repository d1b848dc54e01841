"""A plan's assessment with issue 39's third-pass fixed costs in main's forms and in this
branch's, interleaved run by run in one process (``bench_risk --fixed-costs``).

Main's forms, put back by patching: the navigation noise drawn for every plan (the same
numbers as the bank's, from its stream: the figures stay comparable with ``==``), the
Riccati sweep in numpy (:func:`planner.sim.tracker.riccati`), the nominal masses one call
of the release law per step, and the plan's finiteness check of the figures as a Python
walk with ``np.isfinite`` per number. Prints per release model the p50 of each form, the
ratio, and whether the two forms' figures are identical (JSON, ``wall_ms`` aside).
"""

from __future__ import annotations

import contextlib
import json
import statistics
import time
from collections.abc import Callable, Iterator
from typing import Any
from unittest import mock

import numpy as np

import planner.outcome as outcome
from planner import Planner
from planner.risk import assess_scenario, draws, reference
from planner.sim import tracker


def compare(releases: dict[str, dict], risk_plan: Callable, repeats: int) -> None:
    planner = Planner()
    planner.warm_up()
    print(f"\nthe assessment's fixed costs, main's forms / this branch's, {repeats} runs each")
    print(f"  {'model':<10} {'main forms p50':>15} {'branch p50':>11} {'ratio':>6} {'figures':>10}")
    for name, release in releases.items():
        plan = risk_plan(planner, release)
        times: dict[str, list[float]] = {"main": [], "branch": []}
        figures: dict[str, Any] = {}
        for _ in range(repeats):
            for form in times:
                with _main_forms() if form == "main" else contextlib.nullcontext():
                    started = time.perf_counter()
                    risk = assess_scenario(plan)
                    assert outcome._finite(risk)
                    times[form].append((time.perf_counter() - started) * 1e3)
                figures[form] = _without_wall(risk)
        slow, fast = (statistics.median(times[f]) for f in ("main", "branch"))
        same = "identical" if figures["main"] == figures["branch"] else "DIFFERENT"
        print(f"  {name:<10} {slow:>12.1f} ms {fast:>8.1f} ms {slow / fast:>5.2f}x {same:>10}")


@contextlib.contextmanager
def _main_forms() -> Iterator[None]:
    with (
        mock.patch.object(draws, "navigation_normals", _drawn_afresh),
        mock.patch.object(tracker, "riccati_compiled", tracker.riccati),
        mock.patch.object(reference, "nominal_mass", _mass_per_step),
        mock.patch.object(outcome, "_finite", _walked),
    ):
        yield


def _drawn_afresh(rng: np.random.Generator, samples: int, rows: int) -> np.ndarray:
    seed = rng.bit_generator.seed_seq
    assert isinstance(seed, np.random.SeedSequence)
    child = np.random.SeedSequence(
        seed.entropy, spawn_key=(*seed.spawn_key, draws.NOISE_STREAM), pool_size=seed.pool_size
    )
    return np.random.default_rng(child).standard_normal((rows, 6, samples))


def _mass_per_step(law, grid, release_time, payload_kg, vehicle_kg) -> np.ndarray:
    one = np.ones(1)
    return np.array(
        [
            1.0 / law.inverse_mass(t, h, release_time * one, payload_kg * one, vehicle_kg)[0]
            for t, h in zip(grid.times[:-1], grid.dt, strict=True)
        ]
    )


def _walked(value: Any) -> bool:
    if isinstance(value, dict):
        return all(_walked(v) for v in value.values())
    if isinstance(value, (list, tuple)):
        return all(_walked(v) for v in value)
    if isinstance(value, float) or hasattr(value, "dtype"):
        return bool(np.all(np.isfinite(value)))
    return True


def _without_wall(risk: dict[str, Any] | None) -> str:
    assert risk is not None
    return json.dumps({k: v for k, v in risk.items() if k != "wall_ms"}, sort_keys=True)
