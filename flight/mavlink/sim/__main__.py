"""``python -m flight.mavlink.sim CONFIG.json``: run one simulated vehicle until SIGTERM."""

from __future__ import annotations

import sys

from flight.mavlink.sim.config import SimConfig
from flight.mavlink.sim.simulator import Simulator


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print("usage: python -m flight.mavlink.sim CONFIG.json", file=sys.stderr)
        return 2
    Simulator(SimConfig.load(args[0])).run()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
