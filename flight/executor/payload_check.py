"""Did the payload leave? The vehicle's mass from its thrust against its acceleration.

Newton along the thrust axis u (NED, up): ``m (a - g) . u = f - D . u``, with f the
collective thrust (VFR_HUD's throttle, percent of the motors' full thrust: a
linear thrust model), a the measured acceleration (the derivative of
LOCAL_POSITION_NED's velocity over ``baseline_s``), D the drag of eq. 2 in the
plan's wind, u from ATTITUDE. After the release the estimate must fall by at
least half of what the plan's own mass falls by then; a payload that did not
(or a gripper that refused) is stuck, and the executor flies the failsafe.
Neither stack reports a gripper's state over MAVLink (PX4's payload_deliverer
has no feedback sensor yet, ArduPilot's AP_Gripper none), so the thrust is the signal.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flight.mavlink.vehicle_state import Sample
from planner.model.constants import GRAVITY_MPS2

GRAVITY_NED = np.array([0.0, 0.0, GRAVITY_MPS2])


@dataclass
class StuckDetector:
    """Mass estimates from ``start`` on (executor clock); a verdict after ``window_s``."""

    max_thrust_n: float
    drag_k: float
    wind_ned: np.ndarray
    loaded_kg: float
    start: float
    expected_drop_kg: float
    window_s: float = 0.12
    baseline_s: float = 0.04
    estimates: list[tuple[float, float]] = field(default_factory=list)
    verdict: str | None = None

    def mass_kg(self, before: Sample, after: Sample, thrust_up: np.ndarray) -> float | None:
        if after.thrust_fraction is None or after.at <= before.at:
            return None
        a = (after.velocity - before.velocity) / (after.at - before.at)
        air = after.velocity - self.wind_ned
        drag = self.drag_k * float(np.linalg.norm(air)) * air
        thrust = after.thrust_fraction * self.max_thrust_n
        felt = float((a - GRAVITY_NED) @ thrust_up)
        if felt <= 1.0:
            return None
        return (thrust - float(drag @ thrust_up)) / felt

    def update(self, samples: list[Sample], thrust_up: np.ndarray | None, now: float) -> str | None:
        """'released', 'stuck' or None (not yet); ``samples`` the vehicle's, in order."""
        if self.verdict is not None or now < self.start or thrust_up is None or len(samples) < 2:
            return self.verdict
        after = samples[-1]
        before = next((s for s in reversed(samples) if after.at - s.at >= self.baseline_s), None)
        if before is not None and before.at >= self.start - self.baseline_s:
            mass = self.mass_kg(before, after, thrust_up)
            if mass is not None:
                self.estimates.append((after.at, mass))
        if now >= self.start + self.window_s and self.estimates:
            recent = [m for t, m in self.estimates if t >= self.start]
            estimate = float(np.median(recent)) if recent else float(self.estimates[-1][1])
            dropped = self.loaded_kg - estimate
            self.verdict = "released" if dropped >= 0.5 * self.expected_drop_kg else "stuck"
        return self.verdict
