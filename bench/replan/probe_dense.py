"""Probe: the sampled trajectory (``planner.report.trajectory.sample``) against a git
revision's, on plans of every release model, both drag forms, a wind profile and a
stuck-payload branch: whether the samples and the dense solution are the same numbers
(``==`` of the samples, the dense solution's float64 bits), which path today's ``dense``
takes (the compiled kernel of :mod:`planner.report.dense_kernel` or the numpy
reference), and the best of ``--repeats`` ms of each revision's ``sample`` in one
process, with their ratio.

    .venv/bin/python -m bench.replan.probe_dense [--rev main] [--repeats 10]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from bench.plans.revision import load_revision
from planner import Planner
from planner.report import trajectory

NODES = {"approach": 12, "release": 4, "recovery": 12}
WIND = {"speed_mps": 3.0, "from_bearing_deg": 135.0}
POWER = {"model": "power_law", "exponent": 0.14, "reference_height_m": 10.0}
PAYLOAD = {"mass_kg": 0.85}
REQUESTS = {
    "immediate": {},
    "per-axis drag": {"vehicle": {"drag_model": "per_axis"}},
    "pump": {"payload": {**PAYLOAD, "release": {"model": "pump", "flow_kg_per_s": 2.0}}},
    "bucket": {"payload": {**PAYLOAD, "release": {"model": "bucket"}}},
    "stuck-payload branch": {"safety": {"failsafe": "stuck_payload"}},
    "wind profile": {"environment": {"wind": {**WIND, "profile": POWER}}},
    "wind profile, per-axis drag": {
        "vehicle": {"drag_model": "per_axis"},
        "environment": {"wind": {**WIND, "profile": POWER}},
    },
}


def bitwise(a: np.ndarray, b: np.ndarray) -> bool:
    """The same float64 bits (-0.0 is not 0.0 here, as it is for ``array_equal``)."""
    a, b = np.ascontiguousarray(a, dtype=float), np.ascontiguousarray(b, dtype=float)
    return a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))


def best_ms(function, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        function()
        times.append(time.perf_counter() - started)
    return min(times) * 1e3


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rev", default="main")
    parser.add_argument("--repeats", type=int, default=10)
    args = parser.parse_args(argv)
    old = load_revision(args.rev, "planner/report/trajectory.py")
    planner = Planner(helper=False)
    print(f"| plan | same numbers | path today | {args.rev} ms | today ms | ratio |")
    print("|---|---|---|---:|---:|---:|")
    for name, sections in REQUESTS.items():
        request = {
            "payload": PAYLOAD,
            "environment": {"wind": WIND},
            "constraints": {"heading_deg": 20.0},
            "nodes": NODES,
            "risk": {"samples": 0},
            **sections,
        }
        plan = planner.plan(request).manoeuvre
        assert plan is not None, name
        for label, flown in [(name, plan), (f"{name}, its branch", plan.failsafe)]:
            if flown is None:
                continue
            a, b = old.dense(flown), trajectory.dense(flown)
            same = old.sample(flown) == trajectory.sample(flown) and all(
                bitwise(getattr(a, f), getattr(b, f))
                for f in ("times", "states", "derivatives", "mass")
            )
            path = "numpy" if trajectory.kernel_rate(flown) is None else "kernel"
            before = best_ms(lambda f=flown: old.sample(f), args.repeats)
            today = best_ms(lambda f=flown: trajectory.sample(f), args.repeats)
            row = f"{'yes' if same else 'NO'} | {path} | {before:.2f} | {today:.2f}"
            print(f"| {label} | {row} | {today / before:.3f} |")
    planner.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
