"""ArduPilot GUIDED setpoints: SET_POSITION_TARGET_LOCAL_NED rows (ArduPilot Copter 4.5).

Copter's GUIDED mode takes position, velocity and acceleration together
from SET_POSITION_TARGET_LOCAL_NED in MAV_FRAME_LOCAL_NED (1), about the EKF
origin: offset these target-relative values by the target's position there.
``type_mask`` 0 uses every field (position, velocity, acceleration, yaw,
yaw rate); the FORCE_SET bit (512) stays clear. The fields and their order
are the message's (``time_boot_ms, coordinate_frame, type_mask, x, y, z, vx,
vy, vz, afx, afy, afz, yaw, yaw_rate``), with ``time_boot_ms`` counted from
the start of the stream, plus firedrop's ``stage`` and ``event``.

The release is MAV_CMD_DO_GRIPPER (211) as COMMAND_LONG: param1 the gripper
number (ignored by Copter), param2 = GRIPPER_ACTION_RELEASE (0). Copter
answers MAV_RESULT_FAILED unless the gripper is enabled (GRIP_ENABLE = 1,
and GRIP_TYPE for the hardware); see ``limits``. Setpoints must keep coming
faster than GUID_TIMEOUT (3 s by default) or the vehicle stops.
"""

from __future__ import annotations

from typing import Any

from flight.samples import csv_text, rounded
from flight.stacks.setpoints import setpoints

MAV_FRAME_LOCAL_NED = 1
MAV_CMD_DO_GRIPPER = 211
GRIPPER_ACTION_RELEASE = 0
TYPE_MASK_ALL_FIELDS = 0

HEADER = [
    "time_boot_ms",
    "stage",
    "event",
    "coordinate_frame",
    "type_mask",
    "x",
    "y",
    "z",
    "vx",
    "vy",
    "vz",
    "afx",
    "afy",
    "afz",
    "yaw",
    "yaw_rate",
]


def guided_csv(plan: dict[str, Any], dt: float = 0.02, max_samples: int = 200_000) -> str:
    """SET_POSITION_TARGET_LOCAL_NED fields every ``dt`` s, with the event rows."""
    sp = setpoints(plan, dt, max_samples)
    t0 = float(sp.t_s[0])
    rows = []
    for i in range(len(sp)):
        rows.append(
            [
                round((float(sp.t_s[i]) - t0) * 1e3, 3),
                sp.stage[i],
                sp.event[i],
                MAV_FRAME_LOCAL_NED,
                TYPE_MASK_ALL_FIELDS,
                *(rounded(v) for v in sp.position_ned_m[i]),
                *(rounded(v) for v in sp.velocity_ned_mps[i]),
                *(rounded(v) for v in sp.acceleration_ned_mps2[i]),
                rounded(sp.yaw_rad),
                rounded(sp.yaw_rate_radps),
            ]
        )
    return csv_text(HEADER, rows)
