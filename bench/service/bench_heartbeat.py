"""The longest pause of a worker's heartbeat thread while its planner plans.

A solver worker says it is alive from a thread of its own (``server.pool.worker``);
the pool kills one silent for ``server.pool.heartbeat.TIMEOUT_S``. That is sound only
if a plan never holds the interpreter that long. This builds a warm worker planner
(as a worker does), runs a thread that notes the time every 0.2 s, and plans a set
of requests that build new shapes, fly Monte Carlos and re-plan; it prints, per
request, the plan's time and the thread's longest gap between two notes.

    .venv/bin/python -m bench.service.bench_heartbeat
"""

from __future__ import annotations

import threading
import time

from server.pool.heartbeat import STALE_S, TIMEOUT_S

TICK_S = 0.2
REQUESTS = {
    "default": {"payload": {"mass_kg": 0.85}},
    "risk 5000": {"payload": {"mass_kg": 0.85}, "risk": {"samples": 5000}},
    "failsafe": {"payload": {"mass_kg": 0.85}, "safety": {"failsafe": "stuck_payload"}},
    "risk bound 1e-3": {
        "payload": {"mass_kg": 0.85},
        "safety": {"max_ground_contact_probability": 1e-3},
    },
    "60/10/60 nodes (new shapes)": {
        "payload": {"mass_kg": 0.85},
        "nodes": {"approach": 60, "release": 10, "recovery": 60},
    },
    "bucket 50/20/50 (new shapes)": {
        "payload": {"mass_kg": 0.85, "release": {"model": "bucket"}},
        "nodes": {"approach": 50, "release": 20, "recovery": 50},
    },
    "re-planning loop 1 Hz": {
        "payload": {"mass_kg": 0.85},
        "risk": {"replan_hz": 1.0, "replan_samples": 10},
    },
}


class Ticker:
    """A thread noting the time every :data:`TICK_S`; the longest gap per phase."""

    def __init__(self) -> None:
        self.phase = "warm-up"
        self.worst: dict[str, float] = {}
        self._last = time.monotonic()
        threading.Thread(target=self._run, daemon=True).start()

    def _run(self) -> None:
        while True:
            time.sleep(TICK_S)
            now = time.monotonic()
            gap, self._last = now - self._last, now
            self.worst[self.phase] = max(self.worst.get(self.phase, 0.0), gap)


def main() -> None:
    from server.pool.worker import start_planner

    ticker = Ticker()
    planner = start_planner()
    print(f"warm-up: longest gap {ticker.worst.get('warm-up', 0.0):.2f} s")
    print(f"| request | status | plan s | longest gap s (tick {TICK_S} s) |")
    print("|---|---|---:|---:|")
    for name, request in REQUESTS.items():
        ticker.phase = name
        started = time.monotonic()
        result = planner.plan(request, max_wall_s=20.0)
        print(
            f"| {name} | {result.status} | {time.monotonic() - started:.1f} | "
            f"{ticker.worst.get(name, 0.0):.2f} |"
        )
    worst = max(ticker.worst.values())
    print(f"longest gap {worst:.2f} s; stalled at {STALE_S:g} s, killed at {TIMEOUT_S:g} s")


if __name__ == "__main__":
    main()
