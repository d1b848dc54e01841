"""The conventional drop as the plan carries it (``schemas.ConventionalPlan``), and the ratio.

Built from the conventional plan's own dict (``PlanResult.to_dict``), so its figures
are those of any plan: cost J (eq. 15), release, the re-flight's miss, its risk.
"""

from __future__ import annotations

import math
from typing import Any

from planner.model.fire_zone import Zone
from planner.report.exposure import Exposure, GroundOf, exposure


def conventional_dict(
    plan: dict[str, Any],
    gradient: tuple[float, float],
    zone: Zone,
    with_samples: bool,
    ground: GroundOf | None = None,
) -> dict[str, Any]:
    """The ``conventional`` field of a plan from the conventional plan's dict ``plan``,
    its exposure to the same ``zone``; its samples only ``with_samples``."""
    out: dict[str, Any] = {"status": plan["status"], "reason": plan.get("reason")}
    if plan["status"] != "optimal":
        return out
    samples = plan["trajectory"]
    release = plan["release"]
    speeds = [math.hypot(*s["velocity_mps"]) for s in samples]
    out.update(
        heading_deg=plan["heading_deg"],
        cost=plan["cost"]["total"],
        duration_s=samples[-1]["t_s"] if samples else None,
        release={
            **{k: release[k] for k in _RELEASE_FIELDS},
            "speed_mps": math.hypot(*release["velocity_mps"]),
        },
        exposure=exposure(samples, gradient, zone, ground).to_dict(),
        peak_speed_mps=max(speeds) if speeds else None,
        miss_distance_m=(plan.get("verification") or {}).get("miss_distance_m"),
        risk=plan.get("risk"),
        trajectory=samples if with_samples else None,
    )
    return out


_RELEASE_FIELDS = (
    "time_s",
    "position_m",
    "velocity_mps",
    "height_above_terrain_m",
    "horizontal_distance_m",
    "fall_time_s",
)


def exposure_ratio(aggressive: Exposure, conventional: dict[str, Any]) -> float | None:
    """Conventional time in zone / aggressive time in zone; None when either is missing
    or the aggressive plan never enters the zone (the ratio would be infinite)."""
    other = conventional.get("exposure")
    if other is None or aggressive.time_in_zone_s <= 0.0:
        return None
    return other["time_in_zone_s"] / aggressive.time_in_zone_s
