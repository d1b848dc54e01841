"""The export formats of the flight stacks, dispatched from ``flight.exports.export``."""

from __future__ import annotations

import json
from typing import Any

from flight.missions.mission import MissionOptions

FORMATS = (
    "px4_setpoints",
    "ardupilot_guided",
    "px4_params",
    "ardupilot_params",
    "mrs_meta",
    "ardupilot_waypoints",
)


def mrs_meta(plan: dict[str, Any], dt: float, max_samples: int) -> str:
    """The MRS file's sidecar: the loader's dt and the events, which its lines cannot carry.

    The MRS trajectory loader reads ``x,y,z,heading`` at one fixed dt; an
    extra row at t_rel would shift every later sample, so the release time
    (and its fractional sample index) travel here, with the abort gate (the last time the
    drop can be called off: ``abort_gate`` in the events and in full) and the plan's
    verdict (the ROS 1 loader refuses a comment line).
    """
    from flight.events import event_times
    from flight.samples import resample
    from flight.verdict import of_plan

    samples = resample(plan, dt, max_samples, tail="extrapolate")
    t0 = float(samples.t_s[0])
    gate = plan.get("abort_gate")
    # The release's events first, as they always came; the abort gate after them.
    times = [*event_times(plan), *([("abort_gate", float(gate["time_s"]))] if gate else [])]
    events = [
        {"event": name, "time_s": round(t, 6), "sample": round((t - t0) / dt, 6)}
        for name, t in times
    ]
    return json.dumps(
        {
            "format": "firedrop-mrs-meta/1",
            "plan_id": plan.get("id"),
            "verdict": of_plan(plan),
            "dt_s": dt,
            "samples": len(samples),
            "start_time_s": t0,
            "events": events,
            "abort_gate": gate,
            "frame": "ENU metres about the target; heading = ENU yaw, radians",
        }
    )


def export(
    plan: dict[str, Any],
    fmt: str,
    dt: float,
    max_samples: int,
    mission: MissionOptions | None = None,
) -> str:
    """One of ``FORMATS``; ``mission`` (heights, takeoff, land) is for ardupilot_waypoints."""
    if fmt == "ardupilot_waypoints":
        from flight.missions.waypoints import waypoints_file

        return waypoints_file(plan, mission)
    if fmt == "px4_setpoints":
        from flight.stacks.px4 import px4_setpoints_csv

        return px4_setpoints_csv(plan, dt, max_samples)
    if fmt == "ardupilot_guided":
        from flight.stacks.ardupilot import guided_csv

        return guided_csv(plan, dt, max_samples)
    if fmt == "px4_params":
        from flight.stacks.params_files import px4_params

        return px4_params(plan)
    if fmt == "ardupilot_params":
        from flight.stacks.params_files import ardupilot_parm

        return ardupilot_parm(plan)
    return mrs_meta(plan, dt, max_samples)
