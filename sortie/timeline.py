"""From planned drops to the sortie's answer: each vehicle's timeline, the line covered, the
rate, the exposure, and what limits the rate.

A vehicle leaves its base at t = 0, flies to the start of its first drop at its cruise
speed (the horizontal distance from the base to the plan's start), flies the plan
(its release at ``release.time_s``, its end at the last sample's ``t_s``), flies home
from the plan's end, refills for ``refill_s`` and leaves for the next. A drop whose plan
is not optimal is not flown: it is reported with its status and reason, and the line
it would have held is not counted. The sortie lasts until the last vehicle is home;
its rate is ``covered_m / duration_s`` per hour.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from sortie.layout import Layout
from sortie.targets import covered_m


@dataclass(frozen=True)
class DropOutcome:
    """What became of one drop's plan: the plan, or why there is none."""

    plan_id: str | None
    plan: dict[str, Any] | None
    status: str
    reason: str | None = None


def _flown(outcome: DropOutcome | None) -> bool:
    plan = outcome.plan if outcome else None
    return bool(plan and plan.get("status") == "optimal" and plan.get("trajectory"))


def _local(layout: Layout, index: int, sample: dict[str, Any]) -> np.ndarray:
    """A plan's ENU position (about its target) in the sortie's frame, horizontal."""
    return layout.drops[index].target.xy + np.asarray(sample["position_m"][:2], dtype=float)


def _vehicle_timeline(
    layout: Layout, v: int, outcomes: dict[int, DropOutcome], drops: list[dict[str, Any]]
) -> dict[str, Any]:
    vehicle = layout.request.vehicles[v]
    base, speed = layout.bases[v], vehicle.cruise_speed_mps
    flown = [j for j in layout.orders[v] if _flown(outcomes.get(j))]
    events: list[dict[str, Any]] = []
    t = transit = manoeuvre = refill = 0.0
    for k, j in enumerate(flown):
        plan = outcomes[j].plan
        assert plan is not None
        trajectory = plan["trajectory"]
        start, end = _local(layout, j, trajectory[0]), _local(layout, j, trajectory[-1])
        events.append({"t_s": t, "event": "leave_base", "drop": j})
        leg_in = float(np.linalg.norm(start - base)) / speed
        t += leg_in
        events.append({"t_s": t, "event": "start_drop", "drop": j})
        release = t + float(plan["release"]["time_s"])
        events.append({"t_s": release, "event": "release", "drop": j})
        drops[j].update(start_s=t, release_s=release)
        length = float(trajectory[-1]["t_s"])
        t += length
        events.append({"t_s": t, "event": "end_drop", "drop": j})
        leg_home = float(np.linalg.norm(base - end)) / speed
        t += leg_home
        events.append({"t_s": t, "event": "at_base", "drop": j})
        transit, manoeuvre = transit + leg_in + leg_home, manoeuvre + length
        if k + 1 < len(flown):
            t += vehicle.refill_s
            refill += vehicle.refill_s
            events.append({"t_s": t, "event": "refilled", "drop": j})
    return {
        "vehicle": vehicle.name,
        "events": events,
        "transit_s": transit,
        "manoeuvre_s": manoeuvre,
        "refill_s": refill,
        "end_s": t,
    }


def _drop_entry(layout: Layout, j: int, outcome: DropOutcome | None) -> dict[str, Any]:
    drop = layout.drops[j]
    plan = (outcome.plan if outcome else None) or {}
    exposure = (plan.get("exposure") or {}).get("time_in_zone_s")
    return {
        "index": j,
        "vehicle": layout.request.vehicles[drop.vehicle].name,
        "trip": drop.trip,
        "target": {"lat_deg": drop.target.lat_deg, "lon_deg": drop.target.lon_deg},
        "along_m": drop.target.along_m,
        "approach_bearing_deg": drop.approach_bearing_deg,
        "plan_id": outcome.plan_id if outcome else None,
        "status": outcome.status if outcome else "pending",
        "reason": outcome.reason if outcome else None,
        "heading_deg": plan.get("heading_deg"),
        "exposure_s": exposure if _flown(outcome) else None,
    }


def _limits(layout: Layout, timelines: list[dict[str, Any]]) -> dict[str, Any]:
    """The critical vehicle's time by what it is spent on; endurance when it turned drops
    away from a nearer vehicle, or a trip took more than 95 % of a battery."""
    critical = max(timelines, key=lambda tl: tl["end_s"])
    parts = {k: critical[f"{k}_s"] for k in ("transit", "refill", "manoeuvre")}
    largest = max(parts, key=lambda k: parts[k])
    limiting = largest
    share = parts[largest] / (sum(parts.values()) or 1.0)
    advice = {
        "transit": "a base nearer the line, or a faster cruise, raises the rate most",
        "refill": "a faster refill (or a second payload ready at the base) raises it most",
        "manoeuvre": "the drops themselves set the pace: more vehicles raise it",
        "endurance": "a larger battery (endurance_s) lets the nearest vehicle take its drops",
    }
    if _endurance_binds(layout):
        limiting = "endurance"
    words = (
        f"{limiting}: vehicle {critical['vehicle']!r} is home last at {critical['end_s']:.0f} s; "
        f"of its time {parts['transit']:.0f} s is transit, {parts['refill']:.0f} s refill, "
        f"{parts['manoeuvre']:.0f} s the drops ({100 * share:.0f} % {largest})"
        f"; {advice[limiting]}"
    )
    return {**{f"{k}_s": v for k, v in parts.items()}, "limiting": limiting, "words": words}


def _endurance_binds(layout: Layout) -> bool:
    from sortie.layout import estimated_legs

    targets = [d.target for d in layout.drops]
    legs, _ = estimated_legs(layout.request, layout.bases, targets)
    nearest = np.argmin(legs.trip_s, axis=0)
    barred = ~legs.allowed[nearest, np.arange(len(targets))]
    tight = legs.trip_s > 0.95 * legs.endurance_s[:, None]
    assigned = np.array([d.vehicle for d in layout.drops])
    return bool(barred.any() or tight[assigned, np.arange(len(targets))].any())


def assemble(
    layout: Layout, outcomes: dict[int, DropOutcome], timings: dict[str, float] | None = None
) -> dict[str, Any]:
    """The sortie's answer (valid ``schemas.Sortie``) from the drops' outcomes by index."""
    drops = [_drop_entry(layout, j, outcomes.get(j)) for j in range(len(layout.drops))]
    timelines = [
        _vehicle_timeline(layout, v, outcomes, drops) for v in range(len(layout.request.vehicles))
    ]
    flown = [j for j in range(len(drops)) if _flown(outcomes.get(j))]
    length = layout.line.length_m
    covered = covered_m(length, layout.spacing_m, [drops[j]["along_m"] for j in flown])
    duration = max((tl["end_s"] for tl in timelines), default=0.0)
    _mark_late(layout, drops)
    if len(flown) == len(drops):
        status = "complete"
    else:
        status = "partial" if flown else "failed"
    ocp_ms = sum(
        float((o.plan or {}).get("solver", {}).get("wall_ms", 0.0)) for o in outcomes.values()
    )
    origin = layout.line.origin
    return {
        "status": status,
        "request": layout.request.model_dump(mode="json"),
        "origin": {"lat_deg": origin.lat_deg, "lon_deg": origin.lon_deg},
        "line_length_m": length,
        "spacing_m": layout.spacing_m,
        "drops": drops,
        "timeline": timelines,
        "covered_m": covered,
        "duration_s": duration,
        "rate_m_per_h": covered / duration * 3600.0 if duration > 0 else 0.0,
        "exposure_s": sum(drops[j]["exposure_s"] or 0.0 for j in flown),
        "limits": _limits(layout, timelines),
        "timings": {"routing_ms": layout.routing_ms, "ocp_ms": ocp_ms, **(timings or {})},
    }


def _mark_late(layout: Layout, drops: list[dict[str, Any]]) -> None:
    """A drop started after the fire reached its place (``fire_advance_mps``) says so."""
    speed = layout.request.fire_advance_mps
    if speed is None:
        return
    for drop in drops:
        due = drop["along_m"] / speed
        if drop.get("start_s") is not None and drop["start_s"] > due:
            late = f"late: starts at {drop['start_s']:.0f} s, the fire is there at {due:.0f} s"
            drop["reason"] = f"{drop['reason']}; {late}" if drop["reason"] else late
