"""A plan over a DEM against the same plan on the plane, in one process.

The synthetic ridge of the tests (tests/dem_files.py: 12 m high across a northbound
approach, 22 m before the target; UTM, 2.5 m pixels) and the SRTM sample of Zion
(tests/data/dem/srtm_zion.tif), each planned as the same request without its DEM
(the plane), alternately, after one first plan of each (the DEM's builds its problem
shapes on CasADi's VM: the cold path, printed, not in the medians). Prints per case
the median wall time of each and their ratio, and whether each plan's problem ran on a
compiled library or CasADi's VM.

    .venv/bin/python -m bench.sites.bench_dem [--repeats 7] [--compile]

``--compile`` compiles the fixed-heading problems of both first (about a minute each)
into ``FIREDROP_SOLVER_CACHE``, so that both run on compiled libraries.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))  # the tests' DEM files

BASE: dict[str, Any] = {"payload": {"mass_kg": 0.85}}
QUIET = {"risk": {"samples": 0}, "conventional": {"enabled": False}}


def cases() -> dict[str, tuple[dict[str, Any], str, Any]]:
    """name -> (request without its DEM, DEM id, DEM)."""
    from dem_files import LAT0, LON0, SRTM_ZION, UTM, ridge, site_tiff

    from planner.terrain.dem import read_dem

    ridge_dem = read_dem(site_tiff(ridge, UTM, half_m=250.0), vertical_datum="egm96")
    zion = read_dem(SRTM_ZION, vertical_datum="egm96")
    at_ridge = {**BASE, "target": {"lat_deg": LAT0, "lon_deg": LON0}}
    at_zion = {
        **BASE,
        "target": {"lat_deg": 37.30, "lon_deg": -113.05},
        "start": {"altitude_m": 40.0},
    }
    fixed = {"constraints": {"heading_deg": 0.0}}
    return {
        "ridge, heading 0, solve only": ({**at_ridge, **fixed, **QUIET}, "ridge", ridge_dem),
        "ridge, heading 0, default request": ({**at_ridge, **fixed}, "ridge", ridge_dem),
        "ridge, free heading, solve only": ({**at_ridge, **QUIET}, "ridge", ridge_dem),
        "zion, free heading, solve only": ({**at_zion, **QUIET}, "zion", zion),
    }


def on_dem(request: dict[str, Any], dem_id: str) -> dict[str, Any]:
    return {**request, "environment": {"terrain": {"dem_id": dem_id}}}


def timed(planner: Any, request: dict[str, Any], dems: dict[str, Any]) -> tuple[float, Any]:
    started = time.perf_counter()
    result = planner.plan(request, max_wall_s=30.0, dems=dems)
    return time.perf_counter() - started, result


def compiled(planner: Any, result: Any) -> str:
    """Whether the plan's own problem is on a compiled library."""
    shape = result.raw.shape if result.raw is not None else None
    problem = None if shape is None else planner.problems._problems.get((shape, False))
    return "?" if problem is None else ("compiled" if problem.library else "VM")


def compile_fixed(planner: Any, requests: list[tuple[dict[str, Any], dict[str, Any]]]) -> None:
    for request, dems in requests:
        result = planner.plan(request, max_wall_s=30.0, dems=dems)
        problem = planner.problems._problems[(result.raw.shape, False)]
        if problem.library is None:
            began = time.perf_counter()
            problem.compile()
            print(f"compiled {problem.key} in {time.perf_counter() - began:.0f} s", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--compile", action="store_true")
    args = parser.parse_args()
    from planner import Planner

    planner = Planner()
    planner.warm_up()
    table = cases()
    if args.compile:
        fixed = table["ridge, heading 0, solve only"]
        compile_fixed(planner, [(fixed[0], {}), (on_dem(fixed[0], fixed[1]), {fixed[1]: fixed[2]})])
    ratios = []
    print(
        "case | plane median s | DEM median s | ratio | plane / DEM problem | DEM status | "
        "first plane / DEM plan (the DEM's builds its shapes)"
    )
    for name, (request, dem_id, dem) in table.items():
        dems = {dem_id: dem}
        cold_plane, _ = timed(planner, request, {})
        cold_dem, _ = timed(planner, on_dem(request, dem_id), dems)
        plane_s, dem_s = [], []
        for _ in range(args.repeats):
            t, flat = timed(planner, request, {})
            plane_s.append(t)
            t, over = timed(planner, on_dem(request, dem_id), dems)
            dem_s.append(t)
        ratio = statistics.median(dem_s) / statistics.median(plane_s)
        ratios.append(ratio)
        print(
            f"{name} | {statistics.median(plane_s):.3f} | {statistics.median(dem_s):.3f} | "
            f"{ratio:.2f} | {compiled(planner, flat)} / {compiled(planner, over)} | "
            f"{over.status} | first plans {cold_plane:.2f} / {cold_dem:.2f} s",
            flush=True,
        )
    print(f"median ratio {statistics.median(ratios):.2f}, worst {max(ratios):.2f}")


if __name__ == "__main__":
    main()
