"""Stream a plan over MAVLink: SET_POSITION_TARGET_LOCAL_NED at their times, the gripper at t_rel.

After one HEARTBEAT (a GCS: MAV_TYPE_GCS 6, MAV_AUTOPILOT_INVALID 8) every
setpoint goes out at its own time after the start (``time_boot_ms`` = that
time), MAV_FRAME_LOCAL_NED, type_mask 0 (position, velocity, acceleration,
yaw and yaw rate all used). At the release row a COMMAND_LONG
MAV_CMD_DO_GRIPPER (211) goes out right after its setpoint, param1 = 1
(gripper instance), param2 = GRIPPER_ACTION_RELEASE (0). Needs pymavlink
(``pip install firedrop[mavlink]``). ``dry_run`` sends nothing and returns
what would be sent.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from flight.stacks.ardupilot import (
    GRIPPER_ACTION_RELEASE,
    MAV_CMD_DO_GRIPPER,
    MAV_FRAME_LOCAL_NED,
    TYPE_MASK_ALL_FIELDS,
)
from flight.stacks.setpoints import setpoints

MAV_TYPE_GCS = 6
MAV_AUTOPILOT_INVALID = 8


def schedule(plan: dict[str, Any], dt: float) -> list[tuple[float, str, dict[str, Any]]]:
    """``(seconds after start, message name, fields)`` in sending order."""
    sp = setpoints(plan, dt)
    t0 = float(sp.t_s[0])
    out: list[tuple[float, str, dict[str, Any]]] = []
    for i in range(len(sp)):
        at = float(sp.t_s[i]) - t0
        n, e, d = (float(v) for v in sp.position_ned_m[i])
        vn, ve, vd = (float(v) for v in sp.velocity_ned_mps[i])
        an, ae, ad = (float(v) for v in sp.acceleration_ned_mps2[i])
        fields = {
            "time_boot_ms": int(round(at * 1e3)),
            "coordinate_frame": MAV_FRAME_LOCAL_NED,
            "type_mask": TYPE_MASK_ALL_FIELDS,
            "x": n,
            "y": e,
            "z": d,
            "vx": vn,
            "vy": ve,
            "vz": vd,
            "afx": an,
            "afy": ae,
            "afz": ad,
            "yaw": sp.yaw_rad,
            "yaw_rate": sp.yaw_rate_radps,
        }
        out.append((at, "SET_POSITION_TARGET_LOCAL_NED", fields))
        if sp.event[i] == "release":
            out.append(
                (
                    at,
                    "COMMAND_LONG",
                    {
                        "command": MAV_CMD_DO_GRIPPER,
                        "param1": 1.0,
                        "param2": float(GRIPPER_ACTION_RELEASE),
                    },
                )
            )
    return out


def _sender(connection: Any, target_system: int, target_component: int) -> Callable:
    mav = connection.mav

    def send(name: str, f: dict[str, Any]) -> None:
        if name == "COMMAND_LONG":
            mav.command_long_send(
                target_system,
                target_component,
                f["command"],
                0,
                f["param1"],
                f["param2"],
                0,
                0,
                0,
                0,
                0,
            )
            return
        mav.set_position_target_local_ned_send(
            f["time_boot_ms"],
            target_system,
            target_component,
            f["coordinate_frame"],
            f["type_mask"],
            f["x"],
            f["y"],
            f["z"],
            f["vx"],
            f["vy"],
            f["vz"],
            f["afx"],
            f["afy"],
            f["afz"],
            f["yaw"],
            f["yaw_rate"],
        )

    return send


def stream(
    plan: dict[str, Any],
    to: str,
    dt: float = 0.05,
    target_system: int = 1,
    target_component: int = 1,
    dry_run: bool = False,
) -> list[tuple[float, str, dict[str, Any]]]:
    """Send the schedule to ``to`` (``udp:HOST:PORT``) in real time; return it."""
    plan_schedule = schedule(plan, dt)
    if dry_run:
        return plan_schedule
    if not to.startswith("udp:"):
        raise ValueError(f"--to must be udp:HOST:PORT, got {to!r}")
    from pymavlink import mavutil

    connection = mavutil.mavlink_connection("udpout:" + to[4:], source_system=255)
    try:
        connection.mav.heartbeat_send(MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID, 0, 0, 0)
        send = _sender(connection, target_system, target_component)
        start = time.monotonic()
        for at, name, fields in plan_schedule:
            wait = start + at - time.monotonic()
            if wait > 0:
                time.sleep(wait)
            send(name, fields)
    finally:
        connection.close()
    return plan_schedule
