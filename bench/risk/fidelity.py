"""Plans a real multicopter can fly: what the flight-stack limits cost, how each planning
model flies in the truth model, and the risk of the failsafe and the combined guards.

For the paper's experiment and ``--per-model`` random scenarios per release model
(:mod:`bench.plans.scenarios`, seed 1), each scenario is planned as

- ``today``: eq. 13's drag, no thrust floor (``min_thrust_fraction`` 0) and no pitch-rate
  limit (1800 deg/s): the plans of before the limits;
- ``limits``: eq. 13 with the flight stack's limits (PX4's defaults);
- ``limits+eq2``: the limits and eq. 2's vector drag (the default);
- ``failsafe``: the default with ``safety.failsafe = stuck_payload``;
- ``both``: the failsafe with ``max_ground_contact_probability`` 0.01;

and every plan is flown in the truth model (eq. 2, the motors' lag, the attitude
authority, the rate limit): its ``risk.model_form`` (the nominal controls, open loop and
tracked) and a Monte Carlo of ``--samples`` flights (seed 1) for the closed loop's
ground contact and a stuck payload's crash. ``record`` writes one JSON line per plan
(and resumes a file it finds); ``table`` prints the markdown tables of bench/README.md.

    .venv/bin/python -m bench.risk.fidelity record /tmp/fidelity.jsonl [--per-model 40]
        [--kinds pump]
    .venv/bin/python -m bench.risk.fidelity table /tmp/fidelity.jsonl
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import time
from typing import Any

from bench.plans.scenarios import RELEASES, paper_experiment, random_scenarios

KINDS = ("paper", *RELEASES)
"""What ``record --kinds`` plans: the paper's experiment, each release model's scenarios."""

VARIANTS: dict[str, dict[str, Any]] = {
    "today": {
        "vehicle": {
            "drag_model": "per_axis",
            "min_thrust_fraction": 0.0,
            "max_pitch_rate_deg_per_s": 1800.0,
        }
    },
    "limits": {"vehicle": {"drag_model": "per_axis"}},
    "limits+eq2": {"vehicle": {"drag_model": "vector"}},
    "failsafe": {"vehicle": {"drag_model": "vector"}, "safety": {"failsafe": "stuck_payload"}},
    "both": {
        "vehicle": {"drag_model": "vector"},
        "safety": {"failsafe": "stuck_payload", "max_ground_contact_probability": 0.01},
    },
}


def _merged(request: dict, variant: dict) -> dict:
    out = json.loads(json.dumps(request))
    for section, values in variant.items():
        out[section] = {**out.get(section, {}), **values}
    return out


def _line(kind: str, index: int, variant: str, plan: dict, wall_s: float) -> dict:
    line: dict[str, Any] = {
        "kind": kind,
        "index": index,
        "variant": variant,
        "status": plan["status"],
        "wall_s": wall_s,
    }
    if plan["status"] != "optimal":
        line["reason"] = plan.get("reason")
        return line
    release, risk = plan["release"], plan.get("risk") or {}
    closed = risk.get("closed_loop") or {}
    line.update(
        cost=plan["cost"]["total"],
        t_f=plan["stages"][-1]["end_s"],
        release_height_m=release["height_above_terrain_m"],
        release_distance_m=release["horizontal_distance_m"],
        release_speed_mps=math.hypot(*release["velocity_mps"]),
        model_form=risk.get("model_form"),
        ground_contact=(closed.get("ground_contact_probability") or {}).get("estimate"),
        stuck_crash=(closed.get("stuck_payload_crash_probability") or {}).get("estimate"),
        survives_stuck=(plan.get("verification") or {}).get("survives_release_failure"),
        verdict_go=(plan.get("verdict") or {}).get("go"),
        safety_met=(plan.get("safety") or {}).get("met"),
        rounds=len((plan.get("safety") or {}).get("rounds") or []),
    )
    return line


def record(
    path: str, per_model: int, seed: int, samples: int, kinds: tuple[str, ...] = KINDS
) -> int:
    from flight.finish import finish  # only here: ``table`` runs without the planner
    from planner import Planner

    done = set()
    if os.path.exists(path):
        with open(path) as lines:
            done = {(d["kind"], d["index"], d["variant"]) for d in map(json.loads, lines)}
    planner = Planner()
    requests = [("paper", 0, paper_experiment())] if "paper" in kinds else []
    for model in (m for m in RELEASES if m in kinds):
        requests += [(model, i, r) for i, r in enumerate(random_scenarios(per_model, model, seed))]
    with open(path, "a") as out:
        for kind, index, request in requests:
            for variant, sections in VARIANTS.items():
                if (kind, index, variant) in done:
                    continue
                asked = _merged(request, sections)
                asked["risk"] = {"samples": samples, "seed": 1}
                asked["conventional"] = {"enabled": False}
                started = time.perf_counter()
                plan = finish(planner.plan(asked, max_wall_s=60.0).to_dict(dt_s=0.1))
                line = _line(kind, index, variant, plan, time.perf_counter() - started)
                out.write(json.dumps(line) + "\n")
                out.flush()
                print(kind, index, variant, line["status"], flush=True)
    planner.close()
    return 0


def _read(path: str) -> list[dict]:
    with open(path) as lines:
        return [json.loads(line) for line in lines]


def _median(values: list[float]) -> str:
    return f"{statistics.median(values):.2f}" if values else "-"


def _share(values: list[bool]) -> str:
    return f"{sum(values)}/{len(values)}" if values else "-"


def _gap(rows: list[dict], loop: str, field: str) -> list[float]:
    return [r["model_form"][loop][field] for r in rows if r.get("model_form")]


def limits_table(rows: list[dict]) -> list[str]:
    """What the limits cost, and how each planning model flies in the truth model."""
    out = [
        "| scenarios | plans | optimal | J (median) | release height / distance / speed "
        "(median) | t_f (median) | truth, open loop: |miss| / least clearance (median) | "
        "truth, tracked: least clearance (median) | ground contact, closed loop (mean) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for kind in ("paper", *RELEASES):
        for variant in ("today", "limits", "limits+eq2"):
            part = [r for r in rows if r["kind"] == kind and r["variant"] == variant]
            good = [r for r in part if r["status"] == "optimal"]
            if not part:
                continue
            misses = [abs(m) for m in _gap(good, "open_loop", "miss_m")]
            contact = [r["ground_contact"] for r in good if r["ground_contact"] is not None]
            out.append(
                f"| {kind} | {variant} | {len(good)}/{len(part)} | "
                f"{_median([r['cost'] for r in good])} | "
                f"{_median([r['release_height_m'] for r in good])} / "
                f"{_median([r['release_distance_m'] for r in good])} / "
                f"{_median([r['release_speed_mps'] for r in good])} | "
                f"{_median([r['t_f'] for r in good])} | "
                f"{_median(misses)} / {_median(_gap(good, 'open_loop', 'min_clearance_m'))} | "
                f"{_median(_gap(good, 'closed_loop', 'min_clearance_m'))} | "
                f"{statistics.fmean(contact) if contact else float('nan'):.4f} |"
            )
    return out


def guards_table(rows: list[dict]) -> list[str]:
    """The failsafe and both guards: their risk, flown in the truth model."""
    out = [
        "| scenarios | plans | optimal | J (median) | ground contact, closed loop (mean) | "
        "stuck payload crash, closed loop, its branch flown (mean) | survives a stuck "
        "payload (re-flight) | bound met | go |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for kind in ("paper", *RELEASES):
        for variant in ("limits+eq2", "failsafe", "both"):
            part = [r for r in rows if r["kind"] == kind and r["variant"] == variant]
            good = [r for r in part if r["status"] == "optimal"]
            if not part:
                continue
            contact = [r["ground_contact"] for r in good if r["ground_contact"] is not None]
            stuck = [r["stuck_crash"] for r in good if r["stuck_crash"] is not None]
            met = [bool(r["safety_met"]) for r in good if r["safety_met"] is not None]
            out.append(
                f"| {kind} | {variant} | {len(good)}/{len(part)} | "
                f"{_median([r['cost'] for r in good])} | "
                f"{statistics.fmean(contact) if contact else float('nan'):.4f} | "
                f"{statistics.fmean(stuck) if stuck else float('nan'):.3f} | "
                f"{_share([bool(r['survives_stuck']) for r in good])} | "
                f"{_share(met)} | {_share([bool(r['verdict_go']) for r in good])} |"
            )
    return out


def table(path: str) -> int:
    rows = _read(path)
    print("\n".join(limits_table(rows)))
    print()
    print("\n".join(guards_table(rows)))
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    rec = sub.add_parser("record", help="plan and fly every scenario, one JSON line each")
    rec.add_argument("path")
    rec.add_argument("--per-model", type=int, default=40)
    rec.add_argument("--seed", type=int, default=1)
    # The default request's: the verdict's upper bound needs ~370 contact-free samples.
    rec.add_argument("--samples", type=int, default=500)
    rec.add_argument(
        "--kinds", nargs="+", choices=KINDS, default=list(KINDS), help="the paper, release models"
    )
    tab = sub.add_parser("table", help="the markdown tables of a record")
    tab.add_argument("path")
    args = parser.parse_args(argv)
    if args.command == "record":
        return record(args.path, args.per_model, args.seed, args.samples, tuple(args.kinds))
    return table(args.path)


if __name__ == "__main__":
    sys.exit(main())
