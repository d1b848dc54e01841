"""The tables of docs/risk.md: calibration against the paper's six drops, and sensitivity.

The paper's experiment (section V: Planner().plan with heading 0), flown with
``--samples`` samples (500) of the default uncertainty model, seed ``--seed``:

1. calibration: the paper's measured drops against firedrop's open loop and
   closed loop (the clock trigger, as the paper's system released, and the
   predicted-impact trigger);
2. sensitivity: each factor of :data:`planner.risk.FACTORS` alone;
3. the payload's drag (ballistic coefficients) on the default model;
4. the tracker's thrust limit: the plan's usable 80 % against all 51 N.

    .venv/bin/python -m bench.risk.risk_tables [--samples 500] [--seed 1]
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from planner import Planner
from planner.risk import FACTORS, MonteCarlo, Outcomes, TrackerWeights, Uncertainty, monte_carlo

PAPER = {"payload": {"mass_kg": 0.85}, "constraints": {"heading_deg": 0.0}}
MEASURED = {"along_mean": 0.75, "across_mean": -1.02, "along_std": 1.93, "across_std": 0.78}
"""Section V-B: six drops, mean error and dispersion along x_T and y_T (m)."""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=500)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)
    plan = Planner().plan(PAPER).manoeuvre
    assert plan is not None

    def run(u: Uncertainty, weights: TrackerWeights | None = None) -> MonteCarlo:
        return monte_carlo(plan, u, args.samples, args.seed, weights)

    print(f"samples {args.samples}, seed {args.seed}\n")
    _calibration(run(Uncertainty()))
    _sensitivity(run)
    _payload_drag(run)
    _thrust_limit(run)
    return 0


def _calibration(result: MonteCarlo) -> None:
    print("| | mean along (m) | mean across (m) | std along (m) | std across (m) | CEP50 (m) |")
    print("|---|---|---|---|---|---|")
    m = MEASURED
    print(
        f"| paper, 6 drops | {m['along_mean']:+.2f} | {m['across_mean']:+.2f} | "
        f"{m['along_std']:.2f} | {m['across_std']:.2f} | |"
    )
    for name, o in _loops(result):
        print(
            f"| firedrop, {name} | {o.along.mean():+.2f} | {o.across.mean():+.2f} | "
            f"{o.along.std(ddof=1):.2f} | {o.across.std(ddof=1):.2f} | "
            f"{np.quantile(np.hypot(o.along, o.across), 0.5):.2f} |"
        )
    print()


def _loops(result: MonteCarlo) -> list[tuple[str, Outcomes]]:
    return [
        ("open loop", result.open_loop),
        ("closed loop, clock", result.closed_loop_time_trigger),
        ("closed loop, predicted impact", result.closed_loop),
    ]


def _sensitivity(run) -> None:
    head = "| factor alone |"
    for name in ("open", "closed, clock", "closed, impact"):
        head += f" {name}: std along / across, P(contact) |"
    print(head)
    print("|---|---|---|---|")
    rows = [("all (defaults)", Uncertainty())]
    rows += [(factor, Uncertainty.only(factor)) for factor in FACTORS if factor != "payload_drag"]
    for name, u in rows:
        result = run(u)
        cells = [_cell(o) for _, o in _loops(result)]
        print(f"| {name} | " + " | ".join(cells) + " |")
    print()


def _cell(o: Outcomes) -> str:
    contact = float((o.min_clearance < 0.0).mean())
    return f"{o.along.std(ddof=1):.2f} / {o.across.std(ddof=1):.2f}, {contact:.3f}"


def _payload_drag(run) -> None:
    print("| payload beta (kg/m^2) | closed, impact: mean along / across | std along / across |")
    print("|---|---|---|")
    for beta in (None, 500.0, 150.0, 50.0, 20.0):
        u = dataclasses.replace(Uncertainty(), payload_ballistic_coefficient_kg_per_m2=beta)
        o = run(u).closed_loop
        print(
            f"| {'none (ideal)' if beta is None else f'{beta:g}'} | "
            f"{o.along.mean():+.2f} / {o.across.mean():+.2f} | "
            f"{o.along.std(ddof=1):.2f} / {o.across.std(ddof=1):.2f} |"
        )
    print()


def _thrust_limit(run) -> None:
    print(
        "| tracker thrust limit | "
        + " | ".join(n for n, _ in _loops(run(Uncertainty()))[1:])
        + " |"
    )
    print("|---|---|---|")
    for name, limit in (("usable, 40.8 N (default)", None), ("all motors, 51 N", 51.0)):
        result = run(Uncertainty(), TrackerWeights(thrust_limit_n=limit))
        print(f"| {name} | " + " | ".join(_cell(o) for _, o in _loops(result)[1:]) + " |")
    print()


if __name__ == "__main__":
    raise SystemExit(main())
