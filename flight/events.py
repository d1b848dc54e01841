"""The release and the end of flow as exact samples: rows at t_rel and t_end, not the next sample.

A ground station that triggers the release from an export must see the
event at its own time. ``with_events`` inserts a row at each event time into
a resampled trajectory (or marks the grid sample that already sits there),
interpolated from the plan's own trajectory like the grid itself; the release
row then takes the plan's own release state (``plan["release"]``: the solver's
node, not a line between two samples either side of it) and the mass aboard as
the payload goes (the loaded mass: an immediate release's step comes after it).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from flight.samples import Samples

EVENT_TOLERANCE_S = 1e-9
"""A grid sample this close to an event time is the event's sample."""


def event_times(plan: dict[str, Any]) -> list[tuple[str, float]]:
    """``[("release", t_rel), ("end_of_flow", t_end)]``; the second only for gradual release."""
    release = plan.get("release") or {}
    if "time_s" not in release:
        return []
    events = [("release", float(release["time_s"]))]
    end = release.get("end_time_s")
    if end is not None and float(end) > events[0][1] + EVENT_TOLERANCE_S:
        events.append(("end_of_flow", float(end)))
    return events


def _source(plan: dict[str, Any]) -> tuple[np.ndarray, list[dict[str, Any]]]:
    source = plan["trajectory"]
    t = np.array([s["t_s"] for s in source], dtype=float)
    keep = np.append(np.diff(t) > 0, True)  # The later of equal times wins, as in resample.
    return t[keep], [s for s, k in zip(source, keep, strict=True) if k]


def _insert(samples: Samples, at: int, t: float, plan: dict[str, Any]) -> Samples:
    t_src, src = _source(plan)

    def value(key: str) -> float:
        return float(np.interp(t, t_src, [s[key] for s in src]))

    def vector(key: str) -> np.ndarray:
        values = np.array([s[key] for s in src], dtype=float)
        return np.array([np.interp(t, t_src, values[:, i]) for i in range(3)])

    return replace(
        samples,
        t_s=np.insert(samples.t_s, at, t),
        stage=[*samples.stage[:at], "release", *samples.stage[at:]],
        position_m=np.insert(samples.position_m, at, vector("position_m"), axis=0),
        velocity_mps=np.insert(samples.velocity_mps, at, vector("velocity_mps"), axis=0),
        pitch_rad=np.insert(samples.pitch_rad, at, value("pitch_rad")),
        pitch_ref_rad=np.insert(samples.pitch_ref_rad, at, value("pitch_ref_rad")),
        thrust_n=np.insert(samples.thrust_n, at, value("thrust_n")),
        mass_kg=np.insert(samples.mass_kg, at, value("mass_kg")),
    )


def mass_at_release(plan: dict[str, Any]) -> float:
    """The mass aboard at t_rel, before the release changes it: the plan's sample at
    t_rel (the first of equal times) or the last before it."""
    t_rel = float(plan["release"]["time_s"])
    before = [s for s in plan["trajectory"] if s["t_s"] <= t_rel + EVENT_TOLERANCE_S]
    at = [s for s in before if abs(s["t_s"] - t_rel) <= EVENT_TOLERANCE_S]
    return float((at[0] if at else before[-1])["mass_kg"])


def _exact_release(plan: dict[str, Any], samples: Samples, i: int) -> Samples:
    """Row ``i`` with the plan's own release state and mass."""
    release = plan["release"]
    position, velocity = samples.position_m.copy(), samples.velocity_mps.copy()
    mass = samples.mass_kg.copy()
    if "position_m" in release and "velocity_mps" in release:
        position[i], velocity[i] = release["position_m"], release["velocity_mps"]
    mass[i] = mass_at_release(plan)
    return replace(samples, position_m=position, velocity_mps=velocity, mass_kg=mass)


def with_events(plan: dict[str, Any], samples: Samples) -> Samples:
    """``samples`` with a row at each event time; ``release_index``/``end_of_flow_index`` set.

    Event rows have stage ``release`` (the mechanism is open). An event past
    the end of the plan's trajectory is left out; one between the last grid
    sample and that end (a dt that does not divide the duration) is the last row.
    """
    t_src, _ = _source(plan)
    indices: dict[str, int] = {}
    for name, t_event in event_times(plan):
        if t_event > t_src[-1] + EVENT_TOLERANCE_S or t_event < samples.t_s[0]:
            continue
        near = np.nonzero(np.abs(samples.t_s - t_event) <= EVENT_TOLERANCE_S)[0]
        if len(near):
            indices[name] = int(near[0])
            stage = list(samples.stage)
            stage[int(near[0])] = "release"
            samples = replace(samples, stage=stage)
            continue
        at = int(np.searchsorted(samples.t_s, t_event))
        samples = _insert(samples, at, t_event, plan)
        indices = {k: (i + 1 if i >= at else i) for k, i in indices.items()}
        indices[name] = at
    if "release" in indices:
        samples = _exact_release(plan, samples, indices["release"])
    return replace(
        samples,
        release_index=indices.get("release"),
        end_of_flow_index=indices.get("end_of_flow"),
    )


def event_name(samples: Samples, i: int) -> str:
    """The event of row ``i``: ``release``, ``end_of_flow`` or ``""``."""
    if i == samples.release_index:
        return "release"
    if i == samples.end_of_flow_index:
        return "end_of_flow"
    return ""
