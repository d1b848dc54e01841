"""PX4 offboard setpoints: one row per TrajectorySetpoint (PX4 v1.15, msg/TrajectorySetpoint.msg).

Columns, local NED about the target (offset them by the target's position
in the EKF's local frame):

``timestamp_us, stage, event, x_m, y_m, z_m, vx_mps, vy_mps, vz_mps, ax_mps2,
ay_mps2, az_mps2, jerk_x_mps3, jerk_y_mps3, jerk_z_mps3, yaw_rad, yawspeed_radps,
type_mask``

``timestamp_us`` is TrajectorySetpoint's ``timestamp`` (uint64, microseconds),
counted from the plan's first sample; the jerk is ``jerk[3]``, NaN: PX4 takes a
NaN field as not set.

``x, y, z`` are north, east, down as TrajectorySetpoint's ``position[3]``
(and SET_POSITION_TARGET_LOCAL_NED's ``x, y, z``); ``v*`` and ``a*`` are its
``velocity[3]`` and ``acceleration[3]`` (``vx..``, ``afx..``); ``yaw`` is
the bearing in radians, ``yawspeed`` its rate (0: the heading is fixed).
``type_mask`` is the SET_POSITION_TARGET_LOCAL_NED mask for these fields,
0: nothing ignored (position, velocity, acceleration, yaw and yaw rate all
used). PX4 takes acceleration as acceleration, never as force, so the
FORCE_SET bit (512) is clear. The release row is at t_rel exactly (event
``release``); a pump or bucket's last parcel has a row ``end_of_flow``.
"""

from __future__ import annotations

import math
from typing import Any

from flight.samples import csv_text, rounded
from flight.stacks.setpoints import Setpoints, setpoints

TYPE_MASK_ALL_FIELDS = 0
UNSET_JERK = (math.nan, math.nan, math.nan)
"""TrajectorySetpoint.jerk: NaN, not set (the plan has no jerk of its own to give)."""
"""SET_POSITION_TARGET_LOCAL_NED.type_mask with no POSITION_TARGET_TYPEMASK bit set."""

HEADER = [
    "timestamp_us",
    "stage",
    "event",
    "x_m",
    "y_m",
    "z_m",
    "vx_mps",
    "vy_mps",
    "vz_mps",
    "ax_mps2",
    "ay_mps2",
    "az_mps2",
    "jerk_x_mps3",
    "jerk_y_mps3",
    "jerk_z_mps3",
    "yaw_rad",
    "yawspeed_radps",
    "type_mask",
]


def rows(sp: Setpoints) -> list[list[Any]]:
    """One row per setpoint, in ``HEADER`` order."""
    out = []
    t0 = float(sp.t_s[0])
    for i in range(len(sp)):
        out.append(
            [
                int(round((float(sp.t_s[i]) - t0) * 1e6)),
                sp.stage[i],
                sp.event[i],
                *(rounded(v) for v in sp.position_ned_m[i]),
                *(rounded(v) for v in sp.velocity_ned_mps[i]),
                *(rounded(v) for v in sp.acceleration_ned_mps2[i]),
                *UNSET_JERK,
                rounded(sp.yaw_rad),
                rounded(sp.yaw_rate_radps),
                TYPE_MASK_ALL_FIELDS,
            ]
        )
    return out


def px4_setpoints_csv(plan: dict[str, Any], dt: float = 0.02, max_samples: int = 200_000) -> str:
    """The plan as PX4 TrajectorySetpoint rows every ``dt`` s plus its event rows."""
    return csv_text(HEADER, rows(setpoints(plan, dt, max_samples)))
