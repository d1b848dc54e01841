"""A hand-made sortie for the viewer's tests: a 200 m line, two vehicles at one base, three
drops (two planned, one infeasible), and made-up plans for the planned ones.

Positions are laid out in a local frame by the ellipsoid's radii of curvature at the
line's first point (independent of pymap3d, good to centimetres over a few hundred
metres): :func:`lonlat` and :func:`local` go between the two.
"""

from __future__ import annotations

import math

from made_up_plans import make_plan

import schemas

LAT0, LON0 = 47.2, 8.5
A_M, E2 = 6_378_137.0, 6.69437999014e-3  # WGS84
_S2 = math.sin(math.radians(LAT0)) ** 2
NORTH_M = A_M * (1 - E2) / (1 - E2 * _S2) ** 1.5
EAST_M = A_M / math.sqrt(1 - E2 * _S2) * math.cos(math.radians(LAT0))
GRADE, UPHILL = 20.0, 120.0
LINE = [(0.0, 0.0), (120.0, 10.0), (200.0, 0.0)]
BASE = (100.0, -250.0)
TARGETS = [(40.0, -10.0), (110.0, 0.0), (170.0, -15.0)]


def lonlat(east_m: float, north_m: float) -> list[float]:
    return [LON0 + math.degrees(east_m / EAST_M), LAT0 + math.degrees(north_m / NORTH_M)]


def local(lat_deg: float, lon_deg: float) -> tuple[float, float]:
    return (
        math.radians(lon_deg - LON0) * EAST_M,
        math.radians(lat_deg - LAT0) * NORTH_M,
    )


def _drop(index: int, vehicle: str, trip: int, plan_id: str | None, status: str, **more):
    lon, lat = lonlat(*TARGETS[index])
    return {
        "index": index,
        "vehicle": vehicle,
        "trip": trip,
        "target": {"lat_deg": lat, "lon_deg": lon},
        "along_m": 40.0 + 70.0 * index,
        "approach_bearing_deg": 0.0,
        "plan_id": plan_id,
        "status": status,
        **more,
    }


def _events(vehicle: str, trips: list[tuple[int, float]]) -> dict:
    """Per trip (drop, leave time): 30 s out, 8 s the drop (release at 4 s), 30 s home,
    then 45 s of refill before the next trip."""
    events = []
    for k, (drop, t) in enumerate(trips):
        events += [
            {"t_s": t, "event": "leave_base", "drop": drop},
            {"t_s": t + 30.0, "event": "start_drop", "drop": drop},
            {"t_s": t + 34.0, "event": "release", "drop": drop},
            {"t_s": t + 38.0, "event": "end_drop", "drop": drop},
            {"t_s": t + 68.0, "event": "at_base", "drop": drop},
        ]
        if k + 1 < len(trips):
            events.append({"t_s": t + 113.0, "event": "refilled", "drop": drop})
    end = events[-1]["t_s"] if events else 0.0
    return {
        "vehicle": vehicle,
        "events": events,
        "transit_s": 60.0 * len(trips),
        "manoeuvre_s": 8.0 * len(trips),
        "refill_s": 45.0 * max(len(trips) - 1, 0),
        "end_s": end,
    }


def make_sortie() -> tuple[schemas.Sortie, dict[str, schemas.Plan]]:
    """The sortie and its planned drops' plans by id."""
    base_lon, base_lat = lonlat(*BASE)
    vehicle = {"payload": {"mass_kg": 0.85}, "base": {"lat_deg": base_lat, "lon_deg": base_lon}}
    request = {
        "name": "made-up sortie",
        "fire_line": {"type": "LineString", "coordinates": [lonlat(*p) for p in LINE]},
        "hold_side": "right",
        "spacing_m": 70.0,
        "environment": {"terrain": {"grade_percent": GRADE, "uphill_bearing_deg": UPHILL}},
        "vehicles": [{"name": "alpha", **vehicle}, {"name": "bravo", **vehicle}],
    }
    plans = {
        "p-drop-0": make_plan(
            heading_deg=10.0, plan_id="p-drop-0", grade_percent=GRADE, uphill_bearing_deg=UPHILL
        ),
        "p-drop-2": make_plan(
            heading_deg=340.0, plan_id="p-drop-2", grade_percent=GRADE, uphill_bearing_deg=UPHILL
        ),
    }
    sortie = {
        "id": "s-test-1",
        "status": "partial",
        "request": request,
        "origin": {"lat_deg": LAT0, "lon_deg": LON0},
        "line_length_m": 201.0,
        "spacing_m": 70.0,
        "drops": [
            _drop(0, "alpha", 0, "p-drop-0", "optimal", release_s=34.0, start_s=30.0),
            _drop(
                1,
                "bravo",
                0,
                "p-drop-1",
                "infeasible",
                reason="the solver found no plan within the deadline",
            ),
            _drop(2, "alpha", 1, "p-drop-2", "optimal", release_s=147.0, start_s=143.0),
        ],
        "timeline": [_events("alpha", [(0, 0.0), (2, 113.0)]), _events("bravo", [])],
        "covered_m": 140.0,
        "duration_s": 181.0,
        "rate_m_per_h": 140.0 / 181.0 * 3600.0,
        "exposure_s": 2.5,
        "limits": {
            "limiting": "transit",
            "transit_s": 120.0,
            "refill_s": 45.0,
            "manoeuvre_s": 16.0,
            "words": "transit: vehicle 'alpha' is home last at 181 s",
        },
    }
    return schemas.Sortie.model_validate(sortie), plans
