"""A simulated vehicle at a plan's start for the executor's tests, and what its log says.

:class:`SimVehicle` is :class:`flight.simulator.process.SimProcess` (its own
process on a free loopback port) at ``for_plan``'s place, with readers of its log:
the simulator's own clock and ground truth (what it received, when, and where the
payload landed).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from flight.mavlink.reference import VELOCITY_ONLY
from flight.simulator.config import Faults, SimConfig, for_plan
from flight.simulator.process import SimProcess


class SimVehicle(SimProcess):
    """One simulated vehicle at ``plan``'s start, its log read by the helpers below."""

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
        config: SimConfig = for_plan(plan, stack, "", ready=ready)
        config.faults = faults or Faults()
        config.max_run_s = 300.0
        for name, value in overrides.items():
            setattr(config, name, value)
        super().__init__(config, listen=listen, workdir=tmp_path)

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
