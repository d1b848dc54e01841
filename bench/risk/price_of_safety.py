"""The price of safety: plain, risk-bounded, stuck-payload-survivable and conventional plans.

For the paper's experiment and a few scenarios, each plan's cost J (eq. 15), its
release height and speed, its time in the fire zone (the request's default zone:
5 m about the target, plume 15 m), and the closed-loop ground-contact probability
of an independent Monte Carlo (another seed than the planner's rounds), as a
markdown table for docs/design.md. The conventional row is the plain plan's
``conventional`` drop (inside the envelope of eqs. 3-5).

    .venv/bin/python -m bench.risk.price_of_safety [--flights 4000]
"""

from __future__ import annotations

import argparse
import math
import sys

from planner import Planner
from planner.report.result import PlanResult
from planner.risk.figures import wilson_interval
from planner.risk.montecarlo import monte_carlo
from planner.risk.uncertainty import Uncertainty

SCENARIOS = {
    "paper (0.85 kg, 25 m, heading 0)": {
        "payload": {"mass_kg": 0.85},
        "constraints": {"heading_deg": 0.0},
    },
    "paper, 5 m/s wind from 45 deg": {
        "payload": {"mass_kg": 0.85},
        "environment": {"wind": {"speed_mps": 5.0, "from_bearing_deg": 45.0}},
    },
    "lighter (0.5 kg), 20 % slope": {
        "payload": {"mass_kg": 0.5},
        "environment": {"terrain": {"grade_percent": 20.0, "uphill_bearing_deg": 90.0}},
    },
}
MODES = {
    "plain": {},
    "risk-bounded 1e-3": {"safety": {"max_ground_contact_probability": 1e-3}},
    "stuck-payload survivable": {"safety": {"failsafe": "stuck_payload"}},
}


def _row(name: str, mode: str, result: PlanResult, flights: int) -> str:
    if result.manoeuvre is None:
        return f"| {name} | {mode} | {result.status}: {result.reason} | | | | |"
    plan = result.to_dict(dt_s=0.02)
    outcomes = monte_carlo(result.manoeuvre, Uncertainty(), flights, seed=777)
    contacts = int((outcomes.closed_loop.min_clearance < 0.0).sum())
    lo, hi = wilson_interval(contacts, flights)
    release = plan["release"]
    speed = math.hypot(*release["velocity_mps"])
    return (
        f"| {name} | {mode} | {plan['cost']['total']:.3f} | "
        f"{release['height_above_terrain_m']:.2f} | {speed:.2f} | "
        f"{plan['exposure']['time_in_zone_s']:.2f} | "
        f"{contacts / flights:.4f} [{lo:.4f}, {hi:.4f}] |"
    )


def _rows(planner: Planner, name: str, request: dict, flights: int) -> list[str]:
    """The scenario's rows: each mode, then the plain plan's conventional drop."""
    rows, conventional = [], None
    for mode, extra in MODES.items():
        asked = {**request, **extra, "risk": {"samples": 0}}
        asked["conventional"] = {"enabled": mode == "plain", "trajectory": False}
        result = planner.plan(asked, max_wall_s=60.0)
        conventional = result.conventional if mode == "plain" else conventional
        rows.append(_row(name, mode, result, flights))
    if conventional is not None:
        rows.append(_row(name, "conventional (v <= v_nd)", conventional, flights))
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--flights", type=int, default=4000, help="Monte Carlo flights a plan")
    args = parser.parse_args(argv)
    planner = Planner()
    print(
        "| scenario | plan | J | release height above terrain (m) | release speed (m/s) "
        f"| time in zone (s) | ground contact, closed loop ({args.flights} flights, 95 % CI) |"
    )
    print("|---|---|---|---|---|---|---|")
    for name, request in SCENARIOS.items():
        for row in _rows(planner, name, request, args.flights):
            print(row, flush=True)
    planner.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
