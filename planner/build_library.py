"""Build the library of solved dives (:mod:`planner.library.dives`) by planning many scenarios.

    python -m planner.build_library --out planner/data/dive_library_v1.npz \\
        [--per-model 512] [--workers 2] [--seed 1000]

Each release model's scenarios fill the scenario space with a scrambled Sobol
sequence: wind 0-9 m/s at any bearing against the slope, grade 0-65 %,
payload share 8-42 % of the total mass, usable thrust-to-weight 1.03-1.55,
start 22-85 m out at 13-42 m (a little beyond bench/scenarios.random_scenarios,
so that its edges have neighbours), every other setting the request's default.
Each is planned with the full heading search (no library), its conventional
drop too, in ``--workers`` processes; every accepted basin of each search is
kept with its heading, cost and solution.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import time
from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import qmc

import schemas
from planner.library.dives import (
    ARRAY_NAMES,
    LIBRARY_VERSION,
    fixed_values,
    library_key,
    scenario_features,
)
from planner.model.constants import GRAVITY_MPS2
from planner.model.environment import bearing_deg
from planner.model.scenario import Scenario
from planner.ocp.values import shape_for
from planner.report.result import SolverFigures
from planner.search.attempts import ACCEPTED, Attempt
from planner.search.resample import resample

VEHICLE_KG = 3.02
RELEASES = {
    "immediate": {"model": "immediate"},
    "pump": {"model": "pump", "flow_kg_per_s": 2.0},
    "bucket": {"model": "bucket"},
}
"""The release models and their settings (the pump's flow as bench/scenarios has it)."""

RANGES = {
    "wind_mps": (0.0, 9.0),
    "grade_percent": (0.0, 65.0),
    "wind_against_slope_deg": (0.0, 180.0),
    "payload_share": (0.08, 0.42),
    "thrust_to_weight": (1.03, 1.55),
    "distance_m": (22.0, 85.0),
    "altitude_m": (13.0, 42.0),
}

SAME_BASIN_DEG = 5.0
"""Attempts of one search closer than this in heading are one basin (the cheaper kept)."""


def library_requests(model: str, count: int, seed: int) -> list[dict[str, Any]]:
    """``count`` requests of release ``model`` filling :data:`RANGES` (scrambled Sobol);
    each turned to a random uphill bearing and mirror sense (the features ignore both)."""
    unit = qmc.Sobol(len(RANGES), scramble=True, seed=seed).random(count)
    lo = np.array([r[0] for r in RANGES.values()])
    hi = np.array([r[1] for r in RANGES.values()])
    points = lo + unit * (hi - lo)
    turns = np.random.default_rng(seed + 1).uniform(0.0, 360.0, size=(count, 2))
    out = []
    for (wind, grade, against, share, tw, distance, altitude), (uphill, sense) in zip(
        points, turns, strict=True
    ):
        payload = VEHICLE_KG * share / (1.0 - share)
        mirror = 1.0 if sense < 180.0 else -1.0
        request = {
            "vehicle": {
                "mass_kg": VEHICLE_KG,
                "max_thrust_n": tw * (VEHICLE_KG + payload) * GRAVITY_MPS2 / 0.8,
            },
            "payload": {"mass_kg": payload, "release": RELEASES[model]},
            "environment": {
                "wind": {"speed_mps": wind, "from_bearing_deg": (uphill + mirror * against) % 360},
                "terrain": {"grade_percent": grade, "uphill_bearing_deg": uphill},
            },
            "start": {"distance_m": distance, "altitude_m": altitude},
            "risk": {"samples": 0},
        }
        out.append(schemas.PlanRequest.model_validate(request).model_dump(mode="json"))
    return out


class RecordingSearch:
    """The planner's heading search, keeping each search's scenario and attempts."""

    def __init__(self, inner: Any) -> None:
        self._inner = inner
        self.records: list[tuple[Scenario, list[Attempt]]] = []

    def search(self, scenario: Scenario, figures: SolverFigures, deadline: float):
        attempts = self._inner.search(scenario, figures, deadline)
        self.records.append((scenario, attempts))
        return attempts

    def __getattr__(self, name: str) -> Any:
        return getattr(self._inner, name)


_PLANNER: Any = None


def _planner() -> Any:
    """This process's planner without the library (the full search is what is kept)."""
    global _PLANNER
    if _PLANNER is None:
        from planner.planner import Planner

        _PLANNER = Planner(helper=False, library=False)
        _PLANNER._search = RecordingSearch(_PLANNER._search)
    return _PLANNER


def solve_request(request: dict[str, Any]) -> list[dict[str, Any]]:
    """The library rows of one request: per search (the plan's, its conventional drop's),
    its features and its accepted basins."""
    from planner.model.errors import ScenarioError

    planner = _planner()
    planner._search.records.clear()
    try:
        planner.plan(request, max_wall_s=20.0)
    except ScenarioError:
        return []
    rows = []
    for scenario, attempts in planner._search.records:
        basins = _basins(planner, scenario, attempts)
        if basins:
            features, _ = scenario_features(scenario)
            rows.append(
                {
                    "key": library_key(scenario),
                    "features": features,
                    "basins": basins,
                    "shape": shape_for(scenario, scenario.nodes, True).key,
                    "fixed": fixed_values(scenario),
                }
            )
    return rows


def _basins(planner: Any, scenario: Scenario, attempts: list[Attempt]) -> list[tuple]:
    """(uphill-relative heading, wind-relative heading, cost, float16 blocks) of each
    accepted attempt, one per basin; fixed-heading ones laid onto the free problem."""
    _, frame = scenario_features(scenario)
    free = planner.problems.requested(scenario, True)
    out: list[tuple] = []
    for attempt in sorted(attempts, key=lambda a: a.raw.cost):
        raw = attempt.raw
        if raw.return_status not in ACCEPTED:
            continue
        east, north = attempt.heading_xy or raw.parts["heading"]
        xy = (float(east), float(north))
        heading = bearing_deg(*xy)
        if any(abs((heading - b[0] + 180.0) % 360.0 - 180.0) < SAME_BASIN_DEG for b in out):
            continue
        w = raw.w if raw.shape.heading_free else resample(raw.parts, raw.shape, free, xy)
        out.append((heading, raw.cost, np.asarray(w, dtype=float)[:-2].astype(np.float16)))
    return [(*frame.relative(h), cost, w) for h, cost, w in out]


def assemble(rows: list[dict[str, Any]]) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """The data file's arrays (``<key>/<name>``) and its meta, from all requests' rows."""
    arrays: dict[str, np.ndarray] = {}
    parts: dict[str, Any] = {}
    for key in sorted({r["key"] for r in rows}):
        mine = [r for r in rows if r["key"] == key]
        shape, fixed = mine[0]["shape"], mine[0]["fixed"]
        kept = [r for r in mine if r["shape"] == shape and r["fixed"] == fixed]
        if len(kept) < len(mine):
            print(f"{key}: {len(mine) - len(kept)} rows of another shape or setting left out")
        mine = kept
        scenario_of, heading, cost, guess = [], [], [], []
        for i, row in enumerate(mine):
            for uphill_rel, wind_rel, basin_cost, w in row["basins"]:
                scenario_of.append(i)
                heading.append((uphill_rel, wind_rel))
                cost.append(basin_cost)
                guess.append(w)
        values: dict[str, np.ndarray] = {
            "features": np.array([r["features"] for r in mine], dtype=np.float32),
            "basin_scenario": np.array(scenario_of, dtype=np.int32),
            "basin_heading": np.array(heading, dtype=np.float32),
            "basin_cost": np.array(cost, dtype=np.float64),
            "basin_guess": np.array(guess, dtype=np.float16),
        }
        for name in ARRAY_NAMES:
            arrays[f"{key}/{name}"] = values[name]
        parts[key] = {"shape": shape, "fixed": fixed, "scenarios": len(mine)}
    return arrays, {"version": LIBRARY_VERSION, "parts": parts}


def build(per_model: int, workers: int, seed: int, out: Path) -> dict[str, Any]:
    """Plan every model's requests in ``workers`` processes, the models in turn (so that a
    build cut short covers each alike), writing ``out`` every :data:`CHECKPOINT` plans."""
    per = [library_requests(model, per_model, seed) for model in RELEASES]
    requests = [r for point in zip(*per, strict=True) for r in point]
    started = time.perf_counter()
    rows: list[dict[str, Any]] = []
    meta: dict[str, Any] = {}
    context = multiprocessing.get_context("spawn")  # CasADi's state is not fork-safe
    with context.Pool(workers) as pool:
        for done, request_rows in enumerate(pool.imap(solve_request, requests, chunksize=3), 1):
            rows.extend(request_rows)
            if done % CHECKPOINT == 0 or done == len(requests):
                meta = write(
                    out,
                    rows,
                    seed=seed,
                    planned=done,
                    of=len(requests),
                    build_s=round(time.perf_counter() - started, 1),
                )
                print(
                    f"{done} of {len(requests)} planned, {time.perf_counter() - started:.0f} s",
                    flush=True,
                )
    return meta


CHECKPOINT = 60
"""Plans between two writes of the data file: a long build can be used while it runs."""


def write(out: Path, rows: list[dict[str, Any]], **about: Any) -> dict[str, Any]:
    """The data file of ``rows`` written to ``out`` (whole or not at all); its meta."""
    arrays, meta = assemble(rows)
    meta.update(ranges=RANGES, **about)
    out.parent.mkdir(parents=True, exist_ok=True)
    partial = out.with_name(out.name + ".partial.npz")
    contents: dict[str, Any] = {"meta": np.array(json.dumps(meta)), **arrays}
    np.savez_compressed(partial, **contents)
    partial.replace(out)
    return meta


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--per-model", type=int, default=512)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=1000)
    args = parser.parse_args(argv)
    meta = build(args.per_model, args.workers, args.seed, args.out)
    size_mb = args.out.stat().st_size / 1e6
    counts = {k: v["scenarios"] for k, v in meta["parts"].items()}
    print(f"wrote {args.out}: {size_mb:.2f} MB, scenarios per part {counts}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
