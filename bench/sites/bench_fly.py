"""Flights of the paper's drop against the simulated vehicle: landing miss, heartbeat, aborts.

Plans the paper's drop once (0.85 kg, target 47 N 8 E), then flies it
``--flights`` times per stack (PX4, ArduPilot) against
``flight.simulator`` with its EKF origin about 100 m from the target,
closed loop, and once per stack with the downlink lost 2 s after the mode
switch. Every figure is the simulator's own (its clock and ground truth):
where the payload landed, the executor's heartbeat rate as the vehicle
received it, and from the loss to the first brake setpoint it received.

    .venv/bin/python -m bench.sites.bench_fly [--flights 3] [--replan-hz 5] [--replan-error-m 2]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from flight.executor.executor import Executor
from flight.executor.replanning import ReplanWorker
from flight.finish import finish
from flight.mavlink.options import MAV_COMP_ID_ONBOARD_COMPUTER, FlyOptions
from flight.mavlink.reference import VELOCITY_ONLY
from flight.simulator.config import Faults, for_plan
from flight.simulator.process import SimProcess
from planner import Planner

REQUEST = {"payload": {"mass_kg": 0.85}, "target": {"lat_deg": 47.0, "lon_deg": 8.0}}


def fly_once(
    plan: dict[str, Any], stack: str, faults: Faults, worker: Any, folder: Path, off_m: float
) -> dict:
    """One flight; the simulator's figures and the report's outcome."""
    config = for_plan(plan, stack, "")
    config.faults = faults
    with SimProcess(config, workdir=folder) as vehicle:
        replan_hz = worker.rate_hz if worker else 0.0
        options = FlyOptions(stack=stack, hold_s=0.5, replan_hz=replan_hz, replan_error_m=off_m)
        report = Executor(plan, vehicle.url, options, replanner=worker).run()
        log = vehicle.stop()
    beats = [r[0] for r in log["heartbeats"] if r[2] == MAV_COMP_ID_ONBOARD_COMPUTER]
    landing = log["payload"]["landing_ned"]
    target = report.target_ned_m or [0.0, 0.0, 0.0]
    miss = None if landing is None else float(np.hypot(*(np.array(landing[:2]) - target[:2])))
    onset = next((e["onset"] for e in log["events"] if e["kind"] == "fault"), None)
    brake = None
    if onset is not None:
        brake = next(
            (r[0] for r in log["setpoints"] if r[0] >= onset and r[1] == VELOCITY_ONLY), None
        )
    return {
        "outcome": report.outcome,
        "miss_m": miss,
        "predicted_miss_m": report.release.predicted_miss_m,
        "heartbeat_hz": (len(beats) - 1) / (beats[-1] - beats[0]) if len(beats) > 1 else None,
        "max_heartbeat_gap_s": float(np.max(np.diff(beats))) if len(beats) > 1 else None,
        "abort_latency_s": None if brake is None or onset is None else brake - onset,
        "tracking_error_max_m": report.tracking_error_max_m,
        "replans": len(report.replans),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--flights", type=int, default=3)
    parser.add_argument("--replan-hz", type=float, default=5.0)
    parser.add_argument("--replan-error-m", type=float, default=FlyOptions.replan_error_m)
    args = parser.parse_args(argv)
    planner = Planner()
    plan = finish(planner.plan(REQUEST, max_wall_s=60.0).to_dict())
    planner.close()
    worker = ReplanWorker(args.replan_hz) if args.replan_hz > 0 else None
    folder = Path(tempfile.mkdtemp(prefix="bench-fly-"))
    print(
        "stack      flight     outcome  miss m  predicted m  heartbeat Hz  max gap s  abort s  "
        "track max m  replans"
    )
    try:
        for stack in ("px4", "ardupilot"):
            runs = [("nominal", Faults())] * args.flights + [
                ("link loss", Faults(downlink_loss_s=2.0))
            ]
            for name, faults in runs:
                r = fly_once(plan, stack, faults, worker, folder, args.replan_error_m)
                print(
                    f"{stack:10s} {name:10s} {r['outcome']:8s} {_f(r['miss_m'])} "
                    f"{_f(r['predicted_miss_m'], 11)} {_f(r['heartbeat_hz'], 12)} "
                    f"{_f(r['max_heartbeat_gap_s'], 9)} {_f(r['abort_latency_s'], 7)} "
                    f"{_f(r['tracking_error_max_m'], 11)} {r['replans']:7d}",
                    flush=True,
                )
    finally:
        if worker is not None:
            worker.close()
    return 0


def _f(value: float | None, width: int = 6) -> str:
    return f"{value:{width}.3f}" if value is not None else f"{'-':>{width}s}"


if __name__ == "__main__":
    raise SystemExit(main())
