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

The thrust floor and the pitch rate (the planner's ``vehicle.min_thrust_fraction`` and
``vehicle.max_pitch_rate_deg_per_s``):

- PX4: ``MPC_THR_MIN`` (``multicopter_position_control_limits_params.yaml``: 0.12, range
  0.05-0.5, normalised to full thrust) is the least collective thrust the position
  controller commands in every climb-rate controlled mode, Offboard included: a floor,
  so the plan's least thrust share must be at least it. ``MC_PITCHRATE_MAX``
  (``src/modules/mc_att_control/mc_att_control_params.c``: 220 deg/s, range 0-1800)
  caps the attitude controller's pitch-rate setpoint in every mode but acro.
- ArduPilot: ``ATC_RATE_P_MAX`` (``AC_AttitudeControl.cpp``: 0 deg/s = no limit, range
  0-1080) caps the pitch rate. There is no collective floor parameter; instead the
  mixer (``AP_MotorsMatrix::output_armed_stabilizing``) raises the collective, while the
  attitude loop needs room, up to the point ``ATC_THR_MIX_MAX`` (0.5, range 0.5-0.9) of
  the way from the commanded throttle to the hover throttle ``MOT_THST_HOVER``: a plan
  below that share may be flown with more thrust than it planned during its pitch-over.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

MARGIN = 1.2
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
    bound: str = "cap"
    """"cap": the plan's value must be at most the parameter; "floor": at least it."""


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
        "min_thrust_share",
        "norm",
        1.0,
        0.12,
        0.05,
        0.5,
        True,
        "a floor: the least collective thrust the position controller commands; above the "
        "plan's least thrust the vehicle flies those moments with more thrust than planned; its "
        "description allows 0 with airmode (MC_AIRMODE), below the range's 0.05",
        bound="floor",
    ),
    Parameter("MC_PITCHRATE_MAX", "pitch_rate_deg_s", "deg/s", 1.0, 220.0, 0.0, 1800.0, True),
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
    release = plan.get("release") or {}
    step = 2.0 * float(plan.get("dt_s") or 0.02) + 1e-9
    for key in ("time_s", "end_time_s"):
        if release.get(key) is not None:
            jerk[np.abs(t - float(release[key])) <= step] = 0.0
    thrust = np.array([s["thrust_n"] for s in source], dtype=float)[keep]
    max_thrust = float(((plan.get("request") or {}).get("vehicle") or {}).get("max_thrust_n", 0.0))
    return {
        **_attitude_needs(t, pitch, thrust, max_thrust),
        "tilt_deg": math.degrees(float(np.max(np.abs(pitch)))),
        "horizontal_speed_mps": float(np.max(np.linalg.norm(v[:, :2], axis=1))),
        "climb_speed_mps": max(0.0, float(np.max(v[:, 2]))),
        "descent_speed_mps": max(0.0, float(np.max(-v[:, 2]))),
        "horizontal_acceleration_mps2": float(np.max(np.linalg.norm(a[:, :2], axis=1))),
        "vertical_acceleration_mps2": float(np.max(np.abs(a[:, 2]))),
        "jerk_mps3": float(np.max(jerk)),
    }


def _attitude_needs(
    t: np.ndarray, pitch: np.ndarray, thrust: np.ndarray, max_thrust_n: float
) -> dict[str, float]:
    """The peak pitch rate (deg/s, the samples' finite differences) and the least thrust as
    a share of the motors' full thrust (1 without it: no floor is asked)."""
    rate = np.abs(np.gradient(pitch, t))
    share = float(np.min(thrust)) / max_thrust_n if max_thrust_n > 0.0 else 1.0
    return {"pitch_rate_deg_s": math.degrees(float(np.max(rate))), "min_thrust_share": share}


def _row(p: Parameter, value_si: float) -> dict[str, Any]:
    if p.bound == "floor":
        return _floor_row(p, value_si)
    value = value_si * p.scale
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
    }


FLOOR_TOLERANCE = 1e-4
"""A plan planned on a floor sits on it to the solver's tolerance: that is on it."""


def _floor_row(p: Parameter, value_si: float) -> dict[str, Any]:
    """A floor's row: the plan's least value must be at least the parameter, so the
    recommendation is the default or, below it, the plan's value rounded down."""
    value = value_si * p.scale
    recommended = min(p.default, math.floor(value * 100 + FLOOR_TOLERANCE) / 100)
    if p.range_min is not None:
        recommended = max(recommended, p.range_min)
    return {
        "name": p.name,
        "quantity": p.quantity,
        "unit": p.unit,
        "needed": round(value, 3),
        "default": p.default,
        "default_suffices": value >= p.default - FLOOR_TOLERANCE,
        "recommended": round(recommended, 3),
        "range_min": p.range_min,
        "range_max": p.range_max,
        "within_range": p.range_min is None or value >= p.range_min - FLOOR_TOLERANCE,
        "caps_setpoints": p.caps_setpoints,
        "note": p.note,
        "bound": "floor",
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
        },
        {
            "name": "GRIP_ENABLE",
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
            "note": "MAV_CMD_DO_GRIPPER fails unless the gripper is enabled; set GRIP_TYPE too",
        },
    ]


ARDUPILOT_THR_MIX_MAX = 0.5
"""ATC_THR_MIX_MAX's default (range 0.5-0.9): how far the mixer may raise the collective
towards the hover throttle while the attitude loop needs room."""
ARDUPILOT_HOVER_RANGE = (0.125, 0.6875)
"""MOT_THST_HOVER's range: the hover throttle it learns is clipped to it."""


def _ardupilot_attitude_rows(figures: dict[str, float], plan: dict[str, Any]) -> list[dict]:
    """ATC_RATE_P_MAX (0 = no limit) and the mixer's raised collective (ATC_THR_MIX_MAX
    of the way to MOT_THST_HOVER, the loaded hover share of the motors' full thrust)."""
    vehicle = (plan.get("request") or {}).get("vehicle") or {}
    payload = ((plan.get("request") or {}).get("payload") or {}).get("mass_kg", 0.0)
    weight = (float(vehicle.get("mass_kg", 0.0)) + float(payload)) * 9.80665
    low, high = ARDUPILOT_HOVER_RANGE
    hover = min(max(weight / float(vehicle.get("max_thrust_n", 1.0)), low), high)
    raised = ARDUPILOT_THR_MIX_MAX * hover
    rate, least = figures["pitch_rate_deg_s"], figures["min_thrust_share"]
    above = least >= raised - FLOOR_TOLERANCE
    mixer = (
        f"while the attitude loop needs room the mixer raises the collective to {raised:.2f} "
        f"of full thrust (ATC_THR_MIX_MAX x a hover share of {hover:.2f}); the plan's least "
        f"is {least:.2f}"
    )
    mixer += "" if above else ", so the pitch-over may fly more thrust than planned"
    return [
        {
            "name": "ATC_RATE_P_MAX",
            "quantity": "pitch_rate_deg_s",
            "unit": "deg/s",
            "needed": round(rate, 3),
            "default": 0.0,
            "default_suffices": True,
            "recommended": 0.0,
            "range_min": 0.0,
            "range_max": 1080.0,
            "within_range": rate <= 1080.0,
            "caps_setpoints": True,
            "note": f"0 (the default) sets no limit; a limit must be at least "
            f"{math.ceil(rate * MARGIN)} deg/s",
        },
        {
            "name": "ATC_THR_MIX_MAX",
            "quantity": "min_thrust_share",
            "unit": "",
            "needed": round(least, 3),
            "default": ARDUPILOT_THR_MIX_MAX,
            "default_suffices": above,
            "recommended": ARDUPILOT_THR_MIX_MAX,
            "range_min": 0.5,
            "range_max": 0.9,
            "within_range": above,
            "caps_setpoints": True,
            "note": mixer,
            "bound": "floor",
        },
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
    ardupilot += _ardupilot_attitude_rows(figures, plan)
    return {
        "needed": {k: round(v, 3) for k, v in figures.items()},
        "margin": MARGIN,
        "px4": _stack(PX4_RELEASE, "Offboard (TrajectorySetpoint)", px4),
        "ardupilot": _stack(ARDUPILOT_RELEASE, "GUIDED (SET_POSITION_TARGET_LOCAL_NED)", ardupilot),
    }
