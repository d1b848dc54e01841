"""The PX4 and ArduPilot parameters a plan needs, against each stack's defaults.

``flight_stack_limits(plan)`` reads the plan's trajectory (peak tilt, speeds,
accelerations, jerk) and, for each parameter that caps one of them in the
mode the setpoints are flown in, reports the value needed, the default,
whether the default suffices, and whether the parameter's documented range
even admits the value (the dive needs more descent speed than PX4's
MPC_Z_VEL_MAX_DN may be set to). A pure function of the plan dict: the
service adds it to every plan it stores (``server/jobs.py``) and
``firedrop plan`` to every plan it prints.

Defaults and ranges, checked in the stacks' sources:

- PX4 v1.15: ``src/modules/mc_pos_control/multicopter_position_control_limits_params.yaml``
  (MPC_TILTMAX_AIR, MPC_XY_VEL_MAX, MPC_Z_VEL_MAX_UP, MPC_Z_VEL_MAX_DN) and
  ``multicopter_position_mode_params.yaml`` (MPC_ACC_HOR_MAX, MPC_JERK_MAX).
  ``MulticopterPositionControl.cpp`` applies the tilt and the three velocity
  limits in every mode, Offboard included (``setVelocityLimits``,
  ``setTiltLimit``); the acceleration and jerk limits shape only the
  position-mode trajectory generator, so they do not cap offboard setpoints.
- ArduPilot Copter 4.5: ``ArduCopter/Parameters.cpp`` (ANGLE_MAX, centidegrees,
  ``ArduCopter/config.h`` DEFAULT_ANGLE_MAX 3000; GUID_TIMEOUT),
  ``libraries/AC_WPNav/AC_WPNav.cpp`` and ``.h`` (WPNAV_SPEED 1000,
  WPNAV_SPEED_UP 250, WPNAV_SPEED_DN 150 cm/s; WPNAV_ACCEL 250,
  WPNAV_ACCEL_Z 100 cm/s/s), ``libraries/AC_AttitudeControl/AC_PosControl.cpp``
  (PSC_ANGLE_MAX 0 = use ANGLE_MAX, PSC_JERK_XY and PSC_JERK_Z 5 m/s^3).
  ``ModeGuided::pva_control_start`` sets GUIDED's position controller
  limits from the WPNAV speeds and accelerations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

MARGIN = 1.2
DEFAULT_MAX_THRUST_N = 51.0
"""All motors' thrust of the paper's vehicle (``schemas.Vehicle``'s default)."""
"""Recommended setting = needed x MARGIN (rounded up), never below the default."""

PX4_RELEASE = "PX4 v1.15"
ARDUPILOT_RELEASE = "ArduPilot Copter 4.5"


@dataclass(frozen=True)
class Parameter:
    """One autopilot parameter that caps one quantity of the plan."""

    name: str
    quantity: str  # A key of ``needed``.
    unit: str
    scale: float  # Parameter units per SI unit of the quantity (100 for cm/s).
    default: float
    range_min: float | None
    range_max: float | None
    caps_setpoints: bool
    note: str = ""
    floor: bool = False
    """A lower bound: it suffices at or below the plan's need (the thrust floor)."""


PX4_PARAMETERS = (
    Parameter("MPC_TILTMAX_AIR", "tilt_deg", "deg", 1.0, 45.0, 20.0, 89.0, True),
    Parameter("MPC_XY_VEL_MAX", "horizontal_speed_mps", "m/s", 1.0, 12.0, 0.0, 20.0, True),
    Parameter("MPC_Z_VEL_MAX_UP", "climb_speed_mps", "m/s", 1.0, 3.0, 0.5, 8.0, True),
    Parameter("MPC_Z_VEL_MAX_DN", "descent_speed_mps", "m/s", 1.0, 1.5, 0.5, 4.0, True),
    Parameter(
        "MPC_ACC_HOR_MAX",
        "horizontal_acceleration_mps2",
        "m/s^2",
        1.0,
        5.0,
        2.0,
        15.0,
        False,
        "position mode only: does not cap offboard setpoints",
    ),
    Parameter(
        "MPC_JERK_MAX",
        "jerk_mps3",
        "m/s^3",
        1.0,
        8.0,
        0.5,
        500.0,
        False,
        "position mode only: does not cap offboard setpoints",
    ),
    Parameter(
        "MPC_THR_MIN",
        "thrust_min_fraction",
        "norm",
        1.0,
        0.12,
        0.05,
        0.5,
        True,
        "the collective thrust's floor in every position-controlled mode: above the plan's "
        "least thrust the vehicle flies those moments with more thrust than planned; its "
        "description allows 0 with airmode (MC_AIRMODE), below the range's 0.05",
        floor=True,
    ),
)

ARDUPILOT_PARAMETERS = (
    Parameter("ANGLE_MAX", "tilt_deg", "cdeg", 100.0, 3000.0, 1000.0, 8000.0, True),
    Parameter("WPNAV_SPEED", "horizontal_speed_mps", "cm/s", 100.0, 1000.0, 20.0, 2000.0, True),
    Parameter("WPNAV_SPEED_UP", "climb_speed_mps", "cm/s", 100.0, 250.0, 10.0, 1000.0, True),
    Parameter("WPNAV_SPEED_DN", "descent_speed_mps", "cm/s", 100.0, 150.0, 10.0, 500.0, True),
    Parameter(
        "WPNAV_ACCEL", "horizontal_acceleration_mps2", "cm/s/s", 100.0, 250.0, 50.0, 500.0, True
    ),
    Parameter(
        "WPNAV_ACCEL_Z", "vertical_acceleration_mps2", "cm/s/s", 100.0, 100.0, 50.0, 500.0, True
    ),
    Parameter("PSC_JERK_XY", "jerk_mps3", "m/s^3", 1.0, 5.0, 1.0, 20.0, True),
    Parameter("PSC_JERK_Z", "jerk_mps3", "m/s^3", 1.0, 5.0, 5.0, 50.0, True),
)


def needed(plan: dict[str, Any]) -> dict[str, float] | None:
    """Peak tilt, speeds, accelerations and jerk of the plan's trajectory; None without one.

    Accelerations are d v / d t of the trajectory's velocities; the jerk is
    their derivative, away from (two samples either side of) the release
    and the end of flow, where the mass step makes a jump no controller shapes.
    """
    source = plan.get("trajectory") or []
    if len(source) < 3:
        return None
    t = np.array([s["t_s"] for s in source], dtype=float)
    keep = np.append(np.diff(t) > 0, True)
    t = t[keep]
    v = np.array([s["velocity_mps"] for s in source], dtype=float)[keep]
    pitch = np.array([s["pitch_rad"] for s in source], dtype=float)[keep]
    a = np.gradient(v, t, axis=0)
    jerk = np.linalg.norm(np.gradient(a, t, axis=0), axis=1)
    thrust = np.array([s["thrust_n"] for s in source], dtype=float)[keep]
    vehicle = (plan.get("request") or {}).get("vehicle") or {}
    full = float(vehicle.get("max_thrust_n", DEFAULT_MAX_THRUST_N))
    release = plan.get("release") or {}
    step = 2.0 * float(plan.get("dt_s") or 0.02) + 1e-9
    for key in ("time_s", "end_time_s"):
        if release.get(key) is not None:
            jerk[np.abs(t - float(release[key])) <= step] = 0.0
    return {
        "tilt_deg": math.degrees(float(np.max(np.abs(pitch)))),
        "horizontal_speed_mps": float(np.max(np.linalg.norm(v[:, :2], axis=1))),
        "climb_speed_mps": max(0.0, float(np.max(v[:, 2]))),
        "descent_speed_mps": max(0.0, float(np.max(-v[:, 2]))),
        "horizontal_acceleration_mps2": float(np.max(np.linalg.norm(a[:, :2], axis=1))),
        "vertical_acceleration_mps2": float(np.max(np.abs(a[:, 2]))),
        "jerk_mps3": float(np.max(jerk)),
        "thrust_min_fraction": float(np.min(thrust)) / full,
    }


def _floor_row(p: Parameter, value: float) -> dict[str, Any]:
    """A lower bound: the default suffices at or below the plan's need; recommended is the
    need (rounded down), at most the default, at least the range's start."""
    recommended = min(p.default, math.floor(value * 100) / 100)
    if p.range_min is not None:
        recommended = max(recommended, p.range_min)
    return {
        "name": p.name,
        "quantity": p.quantity,
        "unit": p.unit,
        "needed": round(value, 3),
        "default": p.default,
        "default_suffices": p.default <= value,
        "recommended": round(recommended, 3),
        "range_min": p.range_min,
        "range_max": p.range_max,
        "within_range": p.range_min is None or value >= p.range_min,
        "caps_setpoints": p.caps_setpoints,
        "note": p.note,
        "floor": True,
    }


def _row(p: Parameter, value_si: float) -> dict[str, Any]:
    value = value_si * p.scale
    if p.floor:
        return _floor_row(p, value)
    recommended = max(p.default, math.ceil(value * MARGIN * 10) / 10)
    if p.range_max is not None:
        recommended = min(recommended, p.range_max)
    return {
        "name": p.name,
        "quantity": p.quantity,
        "unit": p.unit,
        "needed": round(value, 3),
        "default": p.default,
        "default_suffices": value <= p.default or not p.caps_setpoints,
        "recommended": round(recommended, 3),
        "range_min": p.range_min,
        "range_max": p.range_max,
        "within_range": p.range_max is None or value <= p.range_max,
        "caps_setpoints": p.caps_setpoints,
        "note": p.note,
        "floor": False,
    }


def _stack(release: str, mode: str, rows: list[dict[str, Any]]) -> dict[str, Any]:
    return {
        "release": release,
        "mode": mode,
        "parameters": rows,
        "defaults_suffice": all(r["default_suffices"] for r in rows),
        "settable": all(r["within_range"] for r in rows if r["caps_setpoints"]),
    }


def _ardupilot_extras(figures: dict[str, float]) -> list[dict[str, Any]]:
    """PSC_ANGLE_MAX (0 = ANGLE_MAX; at most 45 deg) and the gripper, which GUIDED needs too."""
    return [
        {
            "name": "PSC_ANGLE_MAX",
            "quantity": "tilt_deg",
            "unit": "deg",
            "needed": 0.0,
            "default": 0.0,
            "default_suffices": True,
            "recommended": 0.0,
            "range_min": 0.0,
            "range_max": 45.0,
            "within_range": True,
            "caps_setpoints": True,
            "note": f"keep 0 (use ANGLE_MAX): its range stops at 45 deg, the plan tilts "
            f"{figures['tilt_deg']:.1f} deg",
            "floor": False,
        },
        _gripper_row(
            "GRIP_ENABLE",
            "MAV_CMD_DO_GRIPPER fails unless the gripper is enabled; set GRIP_TYPE too",
        ),
    ]


def _gripper_row(name: str, note: str) -> dict[str, Any]:
    """An enable switch the release needs: needed 1, off by default."""
    return {
        "name": name,
        "quantity": "release",
        "unit": "",
        "needed": 1.0,
        "default": 0.0,
        "default_suffices": False,
        "recommended": 1.0,
        "range_min": 0.0,
        "range_max": 1.0,
        "within_range": True,
        "caps_setpoints": True,
        "note": note,
        "floor": False,
    }


def flight_stack_limits(plan: dict[str, Any]) -> dict[str, Any] | None:
    """``{"needed", "margin", "px4", "ardupilot"}`` for a plan with a trajectory, else None."""
    figures = needed(plan)
    if figures is None:
        return None
    px4 = [_row(p, figures[p.quantity]) for p in PX4_PARAMETERS]
    px4.append(
        _gripper_row(
            "PD_GRIPPER_EN",
            "payload_deliverer answers MAV_CMD_DO_GRIPPER with FAILED unless the gripper is "
            "enabled; set PD_GRIPPER_TYPE too",
        )
    )
    ardupilot = [_row(p, figures[p.quantity]) for p in ARDUPILOT_PARAMETERS]
    ardupilot += _ardupilot_extras(figures)
    return {
        "needed": {k: round(v, 3) for k, v in figures.items()},
        "margin": MARGIN,
        "px4": _stack(PX4_RELEASE, "Offboard (TrajectorySetpoint)", px4),
        "ardupilot": _stack(ARDUPILOT_RELEASE, "GUIDED (SET_POSITION_TARGET_LOCAL_NED)", ardupilot),
    }
