"""Compare the plans of two checkouts on the bench's scenario set: same costs, same headings.

A refactoring must not change what the planner answers. ``record`` plans the
paper's experiment and the seeded random scenarios of :mod:`bench.plans.scenarios`
(every release model) and writes one JSON line per plan; ``diff`` reads two
such files and prints every plan whose status, cost or heading differs.

    .venv/bin/python -m bench.plans.compare_plans record before.jsonl [--per-model 70] [--seed 1]
    .venv/bin/python -m bench.plans.compare_plans diff before.jsonl after.jsonl

Run ``record`` in each checkout with the same (or an empty) ``FIREDROP_SOLVER_CACHE``.
"""

from __future__ import annotations

import argparse
import json
import sys

from bench.plans.scenarios import RELEASES, paper_experiment, random_scenarios

COST_TOL = 1e-6
HEADING_TOL_DEG = 1e-4


def record(path: str, per_model: int, seed: int) -> int:
    from planner import Planner  # only here: ``diff`` runs without the planner

    planner = Planner()
    requests = [("paper", 0, paper_experiment())]
    for model in RELEASES:
        requests += [(model, i, r) for i, r in enumerate(random_scenarios(per_model, model, seed))]
    with open(path, "w") as out:
        for kind, index, request in requests:
            plan = planner.plan(request).to_dict(dt_s=0.5)
            line = {
                "kind": kind,
                "index": index,
                "status": plan["status"],
                "cost": (plan.get("cost") or {}).get("total"),
                "heading_deg": plan.get("heading_deg"),
            }
            out.write(json.dumps(line) + "\n")
    planner.close()
    print(f"{len(requests)} plans written to {path}")
    return 0


def _read(path: str) -> dict[tuple[str, int], dict]:
    with open(path) as lines:
        return {(d["kind"], d["index"]): d for d in map(json.loads, lines)}


def _differs(a: dict, b: dict) -> bool:
    if a["status"] != b["status"]:
        return True
    if a["cost"] is None or b["cost"] is None:
        return a["cost"] != b["cost"]
    cost_gap = abs(a["cost"] - b["cost"]) > COST_TOL * max(1.0, abs(a["cost"]))
    heading_gap = abs((a["heading_deg"] - b["heading_deg"] + 180.0) % 360.0 - 180.0)
    return cost_gap or heading_gap > HEADING_TOL_DEG


def diff(before: str, after: str) -> int:
    a, b = _read(before), _read(after)
    if a.keys() != b.keys():
        print(f"different scenario sets: {len(a)} against {len(b)} plans")
        return 1
    differing = [key for key in a if _differs(a[key], b[key])]
    for key in differing:
        print(f"{key}: {a[key]} -> {b[key]}")
    same = len(a) - len(differing)
    print(
        f"{same} of {len(a)} plans the same (cost within {COST_TOL:g} relative, "
        f"heading within {HEADING_TOL_DEG:g} deg)"
    )
    return 1 if differing else 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    verbs = parser.add_subparsers(dest="verb", required=True)
    rec = verbs.add_parser("record", help="plan the scenario set, one JSON line per plan")
    rec.add_argument("path")
    rec.add_argument("--per-model", type=int, default=70)
    rec.add_argument("--seed", type=int, default=1)
    dif = verbs.add_parser("diff", help="print the plans that differ between two records")
    dif.add_argument("before")
    dif.add_argument("after")
    args = parser.parse_args(argv)
    if args.verb == "record":
        return record(args.path, args.per_model, args.seed)
    return diff(args.before, args.after)


if __name__ == "__main__":
    sys.exit(main())
