"""A plan in a wind profile against the same plan in the uniform wind, in one process.

Each case plans a request in the uniform wind (5 m/s from 120 degrees, a 10 % slope)
and the same request with a wind profile (a power law of exponent 0.3, or three measured
layers), alternately, after one first plan of each (a profile's problem shapes are built
on CasADi's VM at its first plan: printed, not in the medians). Prints per case the
median wall time of each, their ratio, and whether each plan's problem ran on a compiled
library or CasADi's VM.

    .venv/bin/python -m bench.sites.bench_wind [--repeats 5] [--compile]

``--compile`` compiles the fixed-heading problems of both first (about a minute each)
into ``FIREDROP_SOLVER_CACHE``, so that both run on compiled libraries.
"""

from __future__ import annotations

import argparse
import copy
import statistics
import time
from typing import Any

from bench.sites.bench_dem import compile_fixed

UNIFORM = {"speed_mps": 5.0, "from_bearing_deg": 120.0}
POWER = {"profile": {"model": "power_law", "exponent": 0.3}}
LAYERS = {
    "profile": {
        "model": "layers",
        "layers": [
            {"height_m": 2.0, "speed_mps": 2.0, "from_bearing_deg": 100.0},
            {"height_m": 10.0, "speed_mps": 5.0, "from_bearing_deg": 120.0},
            {"height_m": 30.0, "speed_mps": 8.0, "from_bearing_deg": 140.0},
        ],
    }
}
BASE: dict[str, Any] = {
    "payload": {"mass_kg": 0.85},
    "environment": {"terrain": {"grade_percent": 10.0, "uphill_bearing_deg": 0.0}},
}
QUIET = {"risk": {"samples": 0}, "conventional": {"enabled": False}}
FIXED = {"constraints": {"heading_deg": 300.0}}


def with_wind(request: dict[str, Any], wind: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(request)
    out["environment"]["wind"] = wind
    return out


def cases() -> dict[str, tuple[dict[str, Any], dict[str, Any]]]:
    """name -> (the request, its profile's wind)."""
    return {
        "power law, heading 300, solve only": ({**BASE, **FIXED, **QUIET}, {**UNIFORM, **POWER}),
        "layers, heading 300, solve only": ({**BASE, **FIXED, **QUIET}, LAYERS),
        "power law, heading 300, default request": ({**BASE, **FIXED}, {**UNIFORM, **POWER}),
        "power law, free heading, solve only": ({**BASE, **QUIET}, {**UNIFORM, **POWER}),
    }


def timed(planner: Any, request: dict[str, Any]) -> tuple[float, Any]:
    started = time.perf_counter()
    result = planner.plan(request, max_wall_s=60.0)
    return time.perf_counter() - started, result


def compiled(planner: Any, result: Any) -> str:
    """Whether the plan's own problem is on a compiled library."""
    shape = result.raw.shape if result.raw is not None else None
    problem = None if shape is None else planner.problems._problems.get((shape, False))
    return "?" if problem is None else ("compiled" if problem.library else "VM")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--compile", action="store_true")
    args = parser.parse_args()
    from planner import Planner

    planner = Planner()
    planner.warm_up()
    table = cases()
    if args.compile:
        request, wind = table["power law, heading 300, solve only"]
        compile_fixed(planner, [(with_wind(request, UNIFORM), {}), (with_wind(request, wind), {})])
    ratios = []
    print(
        "case | uniform median s | profile median s | ratio | uniform / profile problem | "
        "profile status | first uniform / profile plan (the profile's builds its shapes)"
    )
    for name, (request, wind) in table.items():
        uniform, profiled = with_wind(request, UNIFORM), with_wind(request, wind)
        cold_uniform, _ = timed(planner, uniform)
        cold_profile, _ = timed(planner, profiled)
        uniform_s, profile_s = [], []
        for _ in range(args.repeats):
            t, flat = timed(planner, uniform)
            uniform_s.append(t)
            t, sheared = timed(planner, profiled)
            profile_s.append(t)
        ratio = statistics.median(profile_s) / statistics.median(uniform_s)
        ratios.append(ratio)
        print(
            f"{name} | {statistics.median(uniform_s):.3f} | {statistics.median(profile_s):.3f} "
            f"| {ratio:.2f} | {compiled(planner, flat)} / {compiled(planner, sheared)} | "
            f"{sheared.status} | first plans {cold_uniform:.2f} / {cold_profile:.2f} s",
            flush=True,
        )
    print(f"median ratio {statistics.median(ratios):.2f}, worst {max(ratios):.2f}")


if __name__ == "__main__":
    main()
