"""Run one simulated vehicle until SIGTERM or Ctrl-C.

    python -m flight.simulator CONFIG.json
    python -m flight.simulator --plan plans/scenario.json --stack px4 \\
        [--url udpin:127.0.0.1:14540] [--stock] [--log sim.json]

``--plan`` puts the vehicle at that plan's start, its EKF origin about 100 m from
the target, with the parameters the plan needs (``--stock``: the stack's defaults,
which the executor refuses); then ``firedrop fly PLAN --connect
udpout:127.0.0.1:14540 --stack px4`` flies it.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
from pathlib import Path

from flight.simulator.config import SimConfig, for_plan
from flight.simulator.simulator import Simulator


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m flight.simulator", description=__doc__)
    parser.add_argument("config", nargs="?", type=Path, help="a SimConfig JSON file")
    parser.add_argument("--plan", type=Path, help="a plan file: the vehicle at its start")
    parser.add_argument("--stack", choices=("px4", "ardupilot"), default="px4")
    parser.add_argument("--url", default="udpin:127.0.0.1:14540", help="where the vehicle listens")
    parser.add_argument("--stock", action="store_true", help="the stack's default parameters")
    parser.add_argument("--log", help="write the simulator's log here when it stops")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if (args.config is None) == (args.plan is None):
        parser.error("give a CONFIG.json or --plan PLAN, one of them")
    if args.config is not None:
        config = SimConfig.load(args.config)
    else:
        plan = json.loads(args.plan.read_text())
        config = for_plan(plan, args.stack, args.url, ready=not args.stock)
        config.max_run_s = 24 * 3600.0
    if args.log:
        config.log_path = args.log
    simulator = Simulator(config)
    signal.signal(signal.SIGINT, lambda *_: setattr(simulator, "stopping", True))
    simulator.run()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
