"""Failsafe figures: the paper's experiment with and without the stuck-payload branch.

Prints, for the paper's experiment and for a higher start and a lighter
payload, the cost J (eq. 15), the release height and whether the plan
survives a stuck payload, planned without and with ``safety.failsafe``.
Run: ``.venv/bin/python -m bench.risk.failsafe_figures``.
"""

from __future__ import annotations

from planner import Planner

CASES = {
    "paper (0.85 kg, 25 m)": {"payload": {"mass_kg": 0.85}},
    "higher start (0.85 kg, 40 m)": {"payload": {"mass_kg": 0.85}, "start": {"altitude_m": 40.0}},
    "lighter payload (0.5 kg, 25 m)": {"payload": {"mass_kg": 0.5}},
}


def main() -> None:
    planner = Planner()
    print(f"{'scenario':32s} {'failsafe':14s} {'status':8s} {'J':>8s} {'h_rel m':>8s} survives")
    for name, request in CASES.items():
        for failsafe in ("none", "stuck_payload"):
            plan = planner.plan({**request, "safety": {"failsafe": failsafe}}, max_wall_s=10.0)
            d = plan.to_dict()
            if d["status"] != "optimal":
                print(f"{name:32s} {failsafe:14s} {d['status']:8s} {d['reason']}")
                continue
            v = d["verification"]
            print(
                f"{name:32s} {failsafe:14s} {d['status']:8s} {d['cost']['total']:8.3f} "
                f"{d['release']['height_above_terrain_m']:8.2f} {v['survives_release_failure']}"
            )
    planner.close()


if __name__ == "__main__":
    main()
