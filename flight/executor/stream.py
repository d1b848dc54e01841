"""The open-loop schedule of a plan: what ``firedrop stream`` sends, about the target.

``firedrop stream`` is the executor's open loop (``firedrop fly --open-loop``,
:mod:`flight.executor.executor`): the same housekeeping (MAVLink 2, a heartbeat
as an onboard computer at 2 Hz, the vehicle heard and its EKF origin placed,
the checks, setpoints pre-streamed before DO_SET_MODE and its COMMAND_ACK, a
hold at the end and the mode handed back), without re-plans, and the release
on the plan's clock, the gripper's latency led. :func:`schedule` is what its
``--dry-run`` prints: every setpoint at its time after the start, NED about
the target (a vehicle's frame needs its origin, which a dry run does not ask
for), and MAV_CMD_DO_GRIPPER (param1 = 1, param2 = GRIPPER_ACTION_RELEASE)
the latency before t_rel.
"""

from __future__ import annotations

from typing import Any

from flight.executor.release import latency_of
from flight.mavlink.reference import PVA
from flight.stacks.ardupilot import GRIPPER_ACTION_RELEASE, MAV_CMD_DO_GRIPPER, MAV_FRAME_LOCAL_NED
from flight.stacks.setpoints import setpoints


def schedule(plan: dict[str, Any], dt: float) -> list[tuple[float, str, dict[str, Any]]]:
    """``(seconds after start, message name, fields)`` in sending order."""
    sp = setpoints(plan, dt)
    t0 = float(sp.t_s[0])
    release_at = float(plan["release"]["time_s"]) - latency_of(plan) - t0
    out: list[tuple[float, str, dict[str, Any]]] = []
    gripper = {
        "command": MAV_CMD_DO_GRIPPER,
        "param1": 1.0,
        "param2": float(GRIPPER_ACTION_RELEASE),
    }
    for i in range(len(sp)):
        at = float(sp.t_s[i]) - t0
        if gripper and at >= release_at:
            out.append((release_at, "COMMAND_LONG", gripper))
            gripper = {}
        n, e, d = (float(v) for v in sp.position_ned_m[i])
        vn, ve, vd = (float(v) for v in sp.velocity_ned_mps[i])
        an, ae, ad = (float(v) for v in sp.acceleration_ned_mps2[i])
        fields = {
            "time_boot_ms": int(round(at * 1e3)),
            "coordinate_frame": MAV_FRAME_LOCAL_NED,
            "type_mask": PVA,
            **dict(
                zip(
                    ("x", "y", "z", "vx", "vy", "vz", "afx", "afy", "afz"),
                    (n, e, d, vn, ve, vd, an, ae, ad),
                    strict=True,
                )
            ),
            "yaw": sp.yaw_rad,
        }
        out.append((at, "SET_POSITION_TARGET_LOCAL_NED", fields))
    return out
