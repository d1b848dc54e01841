"""A simulated vehicle in its own process for the executor's tests, and what its log says.

:class:`SimVehicle` starts ``python -m flight.mavlink.sim`` on a free loopback UDP
port (it listens, ``udpin``; the executor sends to it, ``udpout``), waits for it
to say it is ready, and on :meth:`stop` ends it and reads its log (the
simulator's own clock and ground truth: what it received, when, and where the
payload landed).
"""

from __future__ import annotations

import json
import socket
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np

from flight.mavlink.reference import VELOCITY_ONLY
from flight.mavlink.sim.config import Faults, SimConfig, for_plan

READY_TIMEOUT_S = 60.0


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class SimVehicle:
    """One simulated vehicle at ``plan``'s start; a context manager."""

    def __init__(
        self,
        plan: dict[str, Any],
        stack: str,
        tmp_path: Path,
        faults: Faults | None = None,
        ready: bool = True,
        listen: bool = True,
        **overrides: Any,
    ) -> None:
        self.port = free_udp_port()
        url = f"udpin:127.0.0.1:{self.port}" if listen else f"udpout:127.0.0.1:{self.port}"
        self.config: SimConfig = for_plan(plan, stack, url, ready=ready)
        self.config.faults = faults or Faults()
        for name, value in overrides.items():
            setattr(self.config, name, value)
        self.config.log_path = str(tmp_path / f"sim-{stack}-{self.port}.json")
        self.config.max_run_s = 300.0
        self.path = tmp_path / f"sim-{stack}-{self.port}.config.json"
        self.config.dump(self.path)
        self.url = f"udpout:127.0.0.1:{self.port}"
        self.process: subprocess.Popen | None = None
        self.log: dict[str, Any] = {}

    def __enter__(self) -> SimVehicle:
        self.process = subprocess.Popen(
            [sys.executable, "-m", "flight.mavlink.sim", str(self.path)],
            stdout=subprocess.PIPE,
            text=True,
        )
        assert self.process.stdout is not None
        line = self.process.stdout.readline()
        assert "simulator ready" in line, f"the simulator did not start: {line!r}"
        return self

    def __exit__(self, *exc: Any) -> None:
        self.stop()

    def stop(self) -> dict[str, Any]:
        if self.process is not None and self.process.poll() is None:
            self.process.terminate()
            self.process.wait(20)
        if not self.log and Path(self.config.log_path).exists():
            self.log = json.loads(Path(self.config.log_path).read_text())
        return self.log

    # --- what the log says ------------------------------------------------------------

    def events(self, kind: str) -> list[dict[str, Any]]:
        return [e for e in self.log["events"] if e["kind"] == kind]

    def landing_miss_m(self, target_ned: list[float]) -> float:
        landing = self.log["payload"]["landing_ned"]
        return float(np.hypot(landing[0] - target_ned[0], landing[1] - target_ned[1]))

    def setpoints(self) -> np.ndarray:
        """Rows: sim time, type_mask, x..afz (11 columns)."""
        return np.array([row[:11] for row in self.log["setpoints"]], dtype=float)

    def first_brake_after(self, t: float) -> float | None:
        """When the first velocity-only (brake) setpoint after ``t`` arrived."""
        for row in self.log["setpoints"]:
            if row[0] >= t and int(row[1]) == VELOCITY_ONLY:
                return float(row[0])
        return None

    def heartbeat_rows(self) -> list[list[Any]]:
        """Heartbeats received: [t, system, component, type, autopilot, mavlink2]."""
        return self.log["heartbeats"]

    def min_height_m(self) -> float:
        """The vehicle's least height above the ground (m) over its track."""
        track = np.array([row[1:4] for row in self.log["track"]], dtype=float)
        return float(np.min(self.config.ground_down_m - track[:, 2]))
