"""A made-up flight of a made-up plan: its flown track the plan's path moved sideways, a
bulge in the middle, at 10 Hz; its predicted landing a little off the target."""

from __future__ import annotations

from datetime import UTC, datetime

import numpy as np

import schemas

BULGE_M = 2.0
"""How far the flown path leaves the planned one, at its middle (east)."""


def make_flight(plan: schemas.Plan, flight_id: str = "flight1") -> schemas.Flight:
    t = np.array([s.t_s for s in plan.trajectory])
    p = np.array([s.position_m for s in plan.trajectory])
    v = np.array([s.velocity_mps for s in plan.trajectory])
    times = np.arange(t[0], t[-1], 0.1)
    bulge = BULGE_M * np.sin(np.pi * (times - t[0]) / (t[-1] - t[0]))
    flown = [
        {
            "t_s": float(at),
            "position_m": [
                float(np.interp(at, t, p[:, k])) + (b if k == 0 else 0.0) for k in range(3)
            ],
            "velocity_mps": [float(np.interp(at, t, v[:, k])) for k in range(3)],
        }
        for at, b in zip(times, bulge, strict=True)
    ]
    report = {
        "plan_id": plan.id,
        "stack": "px4",
        "url": "udpout:127.0.0.1:14540",
        "outcome": "flown",
        "mode_flown": "OFFBOARD",
        "release": {"predicted_landing_m": [0.3, -0.4, 0.0], "predicted_miss_m": 0.5},
        "tracking_error_max_m": 2.1,
        "flown": flown,
    }
    return schemas.Flight(
        id=flight_id,
        plan_id=str(plan.id),
        created_at=datetime(2026, 12, 24, 12, 0, tzinfo=UTC),
        report=schemas.FlightReport.model_validate(report),
    )
