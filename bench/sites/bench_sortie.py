"""Sortie planning time against the number of drops (10, 50, 200) and vehicles (1, 3), and
the share spent in the OCP.

A straight fire line 20 m per drop, bases 400 m off it (spread along it for 3 vehicles),
small nodes (12/4/12), risk off. The layout (targets, legs, OR-Tools routing) is timed
whole, median of ``--repeats``; the OCP is every drop's plan at 10 drops, and above that a
sample of ``--sample`` drops planned, its mean per drop scaled to all of them (the drops
are independent). OCP time is wall time with ``--workers`` processes. Ratios are against
the baseline row (10 drops, 1 vehicle) of the same run.

    python -m bench.sites.bench_sortie [--repeats 3] [--sample 4] [--workers 2]
"""

from __future__ import annotations

import argparse
import statistics
import time

import pymap3d

import schemas
from sortie import lay_out, plan_drops

LAT0, LON0 = 50.0755, 14.4378
SPACING_M = 20.0


def _lonlat(east: float, north: float) -> list[float]:
    lat, lon, _ = pymap3d.enu2geodetic(east, north, 0.0, LAT0, LON0, 0.0)
    return [float(lon), float(lat)]


def request(drops: int, vehicles: int) -> schemas.SortieRequest:
    length = drops * SPACING_M - 1.0
    fleet = []
    for v in range(vehicles):
        lon, lat = _lonlat(length * (v + 0.5) / vehicles, -400.0)
        fleet.append(
            {
                "name": f"v{v}",
                "payload": {"mass_kg": 0.85},
                "base": {"lat_deg": lat, "lon_deg": lon},
                "endurance_s": 3600.0,
                "cruise_speed_mps": 12.0,
            }
        )
    return schemas.SortieRequest.model_validate(
        {
            "fire_line": {"type": "LineString", "coordinates": [_lonlat(0, 0), _lonlat(length, 0)]},
            "hold_side": "right",
            "spacing_m": SPACING_M,
            "vehicles": fleet,
            "drop": {
                "nodes": {"approach": 12, "release": 4, "recovery": 12},
                "risk": {"samples": 0},
            },
        }
    )


def measure(drops: int, vehicles: int, repeats: int, sample: int, workers: int) -> dict:
    asked = request(drops, vehicles)
    layouts = []
    for _ in range(repeats):
        started = time.perf_counter()
        layout = lay_out(asked)
        layouts.append((time.perf_counter() - started, layout))
    layout_s = statistics.median(s for s, _ in layouts)
    layout = layouts[0][1]
    planned = drops if drops <= 10 else sample
    part = type(layout)(**{**layout.__dict__, "drops": layout.drops[:planned]})
    started = time.perf_counter()
    outcomes = plan_drops(part, workers=workers)
    ocp_s = (time.perf_counter() - started) * drops / planned
    optimal = sum(1 for o in outcomes.values() if o.status == "optimal")
    return {
        "drops": drops,
        "vehicles": vehicles,
        "layout_s": layout_s,
        "ocp_s": ocp_s,
        "planned": planned,
        "optimal": optimal,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--sample", type=int, default=4)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    rows = [
        measure(d, v, args.repeats, args.sample, args.workers)
        for d in (10, 50, 200)
        for v in (1, 3)
    ]
    base = rows[0]["layout_s"] + rows[0]["ocp_s"]
    print(
        "| drops | vehicles | layout + routing (s, median) | OCP (s) | OCP share | total (s) "
        "| total / baseline | OCP plans (optimal / planned) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        total = r["layout_s"] + r["ocp_s"]
        scaled = "" if r["planned"] == r["drops"] else " (scaled)"
        print(
            f"| {r['drops']} | {r['vehicles']} | {r['layout_s']:.2f} | {r['ocp_s']:.1f}{scaled} | "
            f"{100 * r['ocp_s'] / total:.0f} % | {total:.1f} | {total / base:.2f} | "
            f"{r['optimal']} / {r['planned']} |"
        )


if __name__ == "__main__":
    main()
