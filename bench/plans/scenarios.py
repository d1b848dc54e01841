"""Seeded scenario classes of the planner benchmark (bench/README.md)."""

from __future__ import annotations

import random

import schemas

RELEASES = {
    "immediate": {"model": "immediate"},
    "pump": {"model": "pump", "flow_kg_per_s": 2.0},
    "bucket": {"model": "bucket"},
}


def paper_experiment() -> dict:
    """Section V: 3.020 kg + 0.850 kg, 51 N at 80 %, no wind, flat, heading fixed at 0."""
    return _full({"payload": {"mass_kg": 0.85}, "constraints": {"heading_deg": 0.0}})


def random_scenarios(count: int, model: str, seed: int) -> list[dict]:
    """Wind 0-8 m/s from anywhere, grade 0-60 % any way, payload 10-40 % of the total
    mass, start 25-80 m out at 15-40 m (the issue's ranges).

    The paper's vehicle cannot lift 40 %: each scenario's motors are sized so the
    loaded vehicle has a usable thrust-to-weight of 1.05-1.5 (the paper's: 1.07).
    """
    rng = random.Random(f"{seed}-{model}")
    vehicle_kg = 3.02
    out = []
    for _ in range(count):
        share = rng.uniform(0.10, 0.40)
        payload_kg = round(vehicle_kg * share / (1.0 - share), 3)
        thrust_to_weight = rng.uniform(1.05, 1.5)
        max_thrust = thrust_to_weight * (vehicle_kg + payload_kg) * 9.80665 / 0.8
        out.append(
            _full(
                {
                    "vehicle": {"mass_kg": vehicle_kg, "max_thrust_n": round(max_thrust, 2)},
                    "payload": {"mass_kg": payload_kg, "release": RELEASES[model]},
                    "environment": {
                        "wind": {
                            "speed_mps": rng.uniform(0.0, 8.0),
                            "from_bearing_deg": rng.uniform(0.0, 360.0),
                        },
                        "terrain": {
                            "grade_percent": rng.uniform(0.0, 60.0),
                            "uphill_bearing_deg": rng.uniform(0.0, 360.0),
                        },
                    },
                    "start": {
                        "distance_m": rng.uniform(25.0, 80.0),
                        "altitude_m": rng.uniform(15.0, 40.0),
                    },
                }
            )
        )
    return out


def _full(request: dict) -> dict:
    """The request with every default filled in, as the service would pass it."""
    return schemas.PlanRequest.model_validate(request).model_dump(mode="json")
