"""The release on the predicted impact, with the release mechanism's latency led.

As :mod:`planner.sim.trigger` computes it: from the measured state, the ideal
ballistic landing (G of eq. 12 on eq. 18's terrain) of a payload let go now,
along x_T; the trigger fires when that landing reaches the aim (the landing of
the plan's own release state, i.e. the target for a plan that aims its first
parcel there). It is armed ``ARM_S`` before the planned release and fires at
the planned release plus ``WINDOW_S`` at the latest.

The payload leaves the mechanism's latency L after the command (the plan's
``request.uncertainty.gripper_latency_s``, or the pump's start latency), and the
measured state is already ``age`` old: the prediction is made from the state
extrapolated by L + age along the plan's acceleration, so the command goes out
L early. Between two estimates the crossing time is extrapolated from the
prediction's rate, so the command can go out within a tick, not on the next one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from flight.mavlink.frames import Plane
from planner.sim.payload_flight import Release, ideal_landing
from planner.sim.trigger import ARM_S, WINDOW_S, predicted_impact


def latency_of(plan: dict) -> float:
    """The release mechanism's mean latency from the plan's uncertainty model (s)."""
    request = plan.get("request") or {}
    uncertainty = request.get("uncertainty") or {}
    model = ((request.get("payload") or {}).get("release") or {}).get("model", "immediate")
    if model == "pump":
        return float(uncertainty.get("pump_start_latency_s", 0.15))
    return float(uncertainty.get("gripper_latency_s", 0.02))


def aim_along(plan: dict, plane: Plane) -> float:
    """Where the plan's own release state lands along x_T (m from the target)."""
    release = plan["release"]
    rows = plane.rows(np.array(release["position_m"]), np.array(release["velocity_mps"]))
    return float(ideal_landing(Release(*rows[:, 0:1]), plane.rise, plane.side).along[0])


def landing_enu(plane: Plane, position: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    """The ideal ballistic landing (ENU about the target) of a payload released here."""
    rows = plane.rows(position, velocity)
    landing = ideal_landing(Release(*rows), plane.rise, plane.side)
    along, across = float(landing.along[0]), float(landing.across[0])
    point = along * plane.x_t + across * plane.y_t
    point[2] = plane.rise * along + plane.side * across
    return point


@dataclass
class ReleaseTrigger:
    """Fires once: on the led prediction reaching ``aim``, or late at the window's end."""

    plane: Plane
    aim: float
    latency_s: float
    previous: tuple[float, float] | None = None
    fired_at: float | None = None
    reason: str = ""
    predictions: list[tuple[float, float]] = field(default_factory=list)

    def led(self, p: np.ndarray, v: np.ndarray, a: np.ndarray, lead_s: float) -> tuple:
        """The state ``lead_s`` ahead along the acceleration ``a``."""
        return p + v * lead_s + 0.5 * a * lead_s**2, v + a * lead_s

    def update(
        self, t: float, release_time: float, p: np.ndarray, v: np.ndarray, a: np.ndarray, age: float
    ) -> float | None:
        """Seconds from now to fire (0: now), or None: not yet. ``t`` is plan time now."""
        if self.fired_at is not None or t < release_time - ARM_S:
            return None
        pl, vl = self.led(p, v, a, self.latency_s + age)
        now = float(predicted_impact(self.plane.rows(pl, vl), self.plane.rise, self.plane.side)[0])
        self.predictions.append((t, now))
        before, self.previous = self.previous, (t, now)
        if now >= self.aim:
            self.reason = "predicted impact"
            return 0.0
        if t >= release_time + WINDOW_S:
            self.reason = "window closed (late)"
            return 0.0
        if before is None or t <= before[0]:
            return None
        rate = (now - before[1]) / (t - before[0])
        if rate <= 0.0:
            return None
        wait = (self.aim - now) / rate
        return wait if math.isfinite(wait) else None
