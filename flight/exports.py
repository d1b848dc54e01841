"""Exports of a plan's trajectory in the formats ground stations and flight stacks read.

Every function takes a plan as a plain dict (``schemas.Plan`` dumped as JSON)
and returns text:

- ``trajectory_json``: samples at a fixed dt, ENU and (with a target) WGS84;
- ``trajectory_csv``: the same as CSV with a header row;
- ``mrs_csv``: the MRS UAV system trajectory loader's ``x, y, z, heading`` lines;
- ``px4_csv``: PX4 local NED setpoints (N, E, D) = (y, x, -z), yaw = bearing;
- ``qgc_plan``: a QGroundControl ``.plan`` mission, a fallback only
  (:mod:`flight.missions.qgc`: relative heights, change speed, gripper).

The plan's abort gate (the last point from which the drop can be called off) travels
where a format can carry it: the ``json`` document's ``abort_gate``, the ``mrs_meta``
sidecar's events, the ``qgc`` file's ``firedrop`` block and the parameter files'
comments. The CSV formats keep their columns (their readers take no comments).

Samples are interpolated linearly from the plan's own trajectory (sampled
at ``plan["dt_s"]``) onto the requested dt. Geodetic positions come from
pymap3d on the WGS84 ellipsoid, about ``plan["request"]["target"]``; each
height names its datum (``alt_ellipsoid_m``, ``alt_amsl_m`` above the EGM96
geoid when ``planner.terrain.geoid`` has its grid, see ``plan_samples.GeodeticPoints``).
"""

from __future__ import annotations

import json
from typing import Any

from flight import dispatch
from flight.events import event_name, with_events
from flight.missions.mission import MissionOptions
from flight.missions.qgc import qgc_plan as qgc_plan_file
from flight.samples import (
    ExportError,
    csv_text,
    geodetic_points,
    mrs_heading_rad,
    plan_heading,
    px4_yaw_rad,
    resample,
    rounded,
    target_of,
)
from flight.verdict import comment_line, of_plan

FORMATS = (
    "json",
    "csv",
    "mrs",
    "px4",
    "qgc",
    "px4_setpoints",
    "ardupilot_guided",
    "px4_params",
    "ardupilot_params",
    "mrs_meta",
    "ardupilot_waypoints",
)


def trajectory_json(plan: dict[str, Any], dt: float = 0.02, max_samples: int = 200_000) -> str:
    """The trajectory as JSON samples at ``dt``, with WGS84 positions when there is a target."""
    samples = with_events(plan, resample(plan, dt, max_samples))
    lla = geodetic_points(plan, samples.position_m)
    # Imported here: the geoid lives with the planner's terrain, and a plan without a
    # target should not pay for importing the planner.
    from planner.terrain.geoid import GEOID_MODEL

    rows = []
    for i in range(len(samples)):
        row: dict[str, Any] = {
            "t_s": rounded(samples.t_s[i]),
            "stage": samples.stage[i],
            "position_m": [rounded(v) for v in samples.position_m[i]],
            "velocity_mps": [rounded(v) for v in samples.velocity_mps[i]],
            "pitch_rad": rounded(samples.pitch_rad[i]),
            "pitch_ref_rad": rounded(samples.pitch_ref_rad[i]),
            "thrust_n": rounded(samples.thrust_n[i]),
            "mass_kg": rounded(samples.mass_kg[i]),
            "event": event_name(samples, i) or None,
        }
        if lla is not None:
            row.update(zip(lla.columns, lla.row(i), strict=True))
        rows.append(row)
    document = {
        "format": "firedrop-trajectory/1",
        "plan_id": plan.get("id"),
        "verdict": of_plan(plan),
        "status": plan.get("status"),
        "frame": "ENU metres about the target on the ground: x east, y north, z up",
        "geodetic": lla.describe() if lla is not None else None,
        "geoid": GEOID_MODEL if lla is not None and lla.alt_amsl_m is not None else None,
        "target": target_of(plan),
        "heading_deg": plan.get("heading_deg"),
        "dt_s": dt,
        "release_time_s": (plan.get("release") or {}).get("time_s"),
        "abort_gate": plan.get("abort_gate"),
        "samples": rows,
    }
    return json.dumps(document, separators=(",", ":"))


def trajectory_csv(plan: dict[str, Any], dt: float = 0.02, max_samples: int = 200_000) -> str:
    """The trajectory as CSV (header row), ENU, plus WGS84 columns when there is a target."""
    samples = with_events(plan, resample(plan, dt, max_samples))
    lla = geodetic_points(plan, samples.position_m)
    header = [
        "t_s",
        "stage",
        "x_m",
        "y_m",
        "z_m",
        "vx_mps",
        "vy_mps",
        "vz_mps",
        "pitch_rad",
        "pitch_ref_rad",
        "thrust_n",
        "mass_kg",
        "event",
    ]
    if lla is not None:
        header += lla.columns
    rows = []
    for i in range(len(samples)):
        row = [
            rounded(samples.t_s[i]),
            samples.stage[i],
            *(rounded(v) for v in samples.position_m[i]),
            *(rounded(v) for v in samples.velocity_mps[i]),
            rounded(samples.pitch_rad[i]),
            rounded(samples.pitch_ref_rad[i]),
            rounded(samples.thrust_n[i]),
            rounded(samples.mass_kg[i]),
            event_name(samples, i),
        ]
        if lla is not None:
            row += lla.row(i)
        rows.append(row)
    return csv_text(header, rows)


def mrs_csv(plan: dict[str, Any], dt: float = 0.2, max_samples: int = 200_000) -> str:
    """MRS UAV system trajectory: one ``x,y,z,heading`` line per ``dt``, no header.

    Positions are ENU about the target; heading is the ENU yaw (counter-clockwise
    from east, radians). The loader's ``dt`` parameter must equal this ``dt``; a
    duration it does not divide ends one line past the plan, its last state moved on
    at its velocity, so the plan's end is not dropped.
    """
    samples = resample(plan, dt, max_samples, tail="extrapolate")
    heading = rounded(mrs_heading_rad(plan_heading(plan)))
    rows = [[*(rounded(v) for v in samples.position_m[i]), heading] for i in range(len(samples))]
    return csv_text([], rows, with_header=False)


def px4_csv(plan: dict[str, Any], dt: float = 0.02, max_samples: int = 200_000) -> str:
    """PX4 trajectory setpoints in local NED about the target: (N, E, D) = (y, x, -z).

    ``yaw_rad`` is the bearing in radians (clockwise from north). WGS84
    columns follow when the request gave the target.
    """
    samples = with_events(plan, resample(plan, dt, max_samples))
    yaw = rounded(px4_yaw_rad(plan_heading(plan)))
    lla = geodetic_points(plan, samples.position_m)
    header = [
        "t_s",
        "n_m",
        "e_m",
        "d_m",
        "vn_mps",
        "ve_mps",
        "vd_mps",
        "yaw_rad",
        "thrust_n",
        "event",
    ]
    if lla is not None:
        header += lla.columns
    rows = []
    for i in range(len(samples)):
        x, y, z = samples.position_m[i]
        vx, vy, vz = samples.velocity_mps[i]
        row = [
            rounded(samples.t_s[i]),
            rounded(y),
            rounded(x),
            rounded(-z),
            rounded(vy),
            rounded(vx),
            rounded(-vz),
            yaw,
            rounded(samples.thrust_n[i]),
            event_name(samples, i),
        ]
        if lla is not None:
            row += lla.row(i)
        rows.append(row)
    return csv_text(header, rows)


def qgc_plan(
    plan: dict[str, Any], vehicle: str | None = None, mission: MissionOptions | None = None
) -> str:
    """A QGroundControl ``.plan`` fallback mission; see ``flight.missions.qgc``."""
    return qgc_plan_file(plan, vehicle, mission)


COMMENTED_FORMATS = ("px4_params", "ardupilot_params")
"""Formats whose readers take ``#`` lines as comments (QGroundControl's ``.params``, Mission
Planner's and MAVProxy's ``.parm``): the verdict is their first line. The JSON formats
carry it as a field (json, mrs_meta; qgc in its ``firedrop`` object). CSV has no comments
(a CSV reader takes a ``#`` line for the header), nor do the MRS loader's lines or the
``.waypoints`` file: they carry none (docs/service.md, "Exports")."""


def export(
    plan: dict[str, Any],
    fmt: str,
    dt: float = 0.02,
    max_samples: int = 200_000,
    vehicle: str | None = None,
    mission: MissionOptions | None = None,
) -> str:
    """Dispatch on the format name (one of ``FORMATS``).

    ``vehicle`` is the qgc MAV_TYPE name; ``mission`` (heights, takeoff, land)
    shapes the qgc and ardupilot_waypoints missions. The plan's go/no-go verdict heads
    every format that can carry it (:data:`COMMENTED_FORMATS`, and the JSON ones' field).
    """
    text = _export(plan, fmt, dt, max_samples, vehicle, mission)
    return comment_line(plan) + text if fmt in COMMENTED_FORMATS else text


def _export(
    plan: dict[str, Any],
    fmt: str,
    dt: float,
    max_samples: int,
    vehicle: str | None,
    mission: MissionOptions | None,
) -> str:
    if fmt == "json":
        return trajectory_json(plan, dt, max_samples)
    if fmt == "csv":
        return trajectory_csv(plan, dt, max_samples)
    if fmt == "mrs":
        return mrs_csv(plan, dt, max_samples)
    if fmt == "px4":
        return px4_csv(plan, dt, max_samples)
    if fmt == "qgc":
        return qgc_plan(plan, vehicle, mission)
    if fmt in dispatch.FORMATS:  # PX4/ArduPilot setpoints, parameter files
        return dispatch.export(plan, fmt, dt, max_samples, mission)
    raise ExportError("format", f"unknown format {fmt!r}; use one of {', '.join(FORMATS)}", fmt)
