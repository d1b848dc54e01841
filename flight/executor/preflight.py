"""Before anything moves: is the vehicle one this plan can be flown on, here and now?

Each check gives a refusal in words (what is wrong, the value, what to change)
or passes: a heartbeat from the stack asked for, armed, in the air
(EXTENDED_SYS_STATE), the estimator healthy (where its status is sent), at the
plan's start within a tolerance and nearly still, and the flight-stack limits
the plan needs (``plan["flight_stack_limits"]``, :mod:`flight.stacks.limits`):
every parameter that caps setpoints in OFFBOARD or GUIDED at least the plan's
need, the gripper enabled. The thrust floor (PX4 ``MPC_THR_MIN``) above the plan's
least thrust is a warning: the vehicle then flies those moments with more thrust
than planned, which the re-plans see.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flight.mavlink.modes import PX4, StackModes
from flight.mavlink.vehicle_state import VehicleState

PARAM_TOLERANCE = 1e-6


@dataclass
class Checks:
    """What the checks found: refusals stop the flight, warnings go in the report."""

    refusals: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    passed: list[str] = field(default_factory=list)

    def check(self, ok: bool, passed: str, refusal: str) -> None:
        (self.passed if ok else self.refusals).append(passed if ok else refusal)


def needed_parameters(plan: dict[str, Any], stack: str) -> list[dict[str, Any]]:
    """The limit rows the executor checks on the vehicle."""
    limits = (plan.get("flight_stack_limits") or {}).get(stack) or {}
    return [
        r for r in limits.get("parameters", []) if r["caps_setpoints"] or r.get("bound") == "floor"
    ]


def check_vehicle(
    state: VehicleState, modes: StackModes, start_ned: np.ndarray, tolerance_m: float
) -> Checks:
    """The vehicle's own state: stack, armed, flying, estimator, at the start."""
    checks = Checks()
    checks.check(
        state.autopilot == modes.autopilot,
        f"autopilot {state.autopilot} is {modes.stack}",
        f"the vehicle's heartbeat says autopilot {state.autopilot}, not {modes.stack} "
        f"({modes.autopilot}): give --stack to match the vehicle",
    )
    checks.check(state.armed, "armed", "the vehicle is not armed: arm it and take off first")
    checks.check(
        state.in_air,
        "in the air",
        f"the vehicle is not flying (EXTENDED_SYS_STATE landed_state {state.landed_state}): "
        "take off and fly to the plan's start first",
    )
    healthy = state.estimator_healthy()
    if healthy is None:
        checks.warnings.append("no ESTIMATOR_STATUS or EKF_STATUS_REPORT heard: not checked")
    else:
        checks.check(
            healthy,
            "estimator healthy",
            f"the estimator is not healthy (flags 0x{state.estimator_flags:x}): it needs "
            "attitude, velocity and absolute position without a GPS glitch",
        )
    if state.sample is not None:
        off = float(np.linalg.norm(state.sample.position - start_ned))
        speed = float(np.linalg.norm(state.sample.velocity))
        checks.check(
            off <= tolerance_m and speed <= 1.0,
            f"at the start ({off:.2f} m, {speed:.2f} m/s)",
            f"the vehicle is {off:.1f} m from the plan's start (tolerance {tolerance_m:g} m) "
            f"moving at {speed:.1f} m/s: hold at local NED "
            f"({start_ned[0]:.1f}, {start_ned[1]:.1f}, {start_ned[2]:.1f}) m first",
        )
    return checks


def check_parameters(plan: dict[str, Any], state: VehicleState, stack: str, checks: Checks) -> None:
    """The vehicle's parameters against what the plan needs of them."""
    bytewise = stack == PX4
    for row in needed_parameters(plan, stack):
        name, needed = row["name"], float(row["needed"])
        value = state.param(name, bytewise)
        if value is None:
            checks.refusals.append(
                f"{name}: the vehicle did not answer PARAM_REQUEST_READ for it; the plan "
                f"needs {needed:g} {row['unit']}"
            )
        elif name == "ATC_THR_MIX_MAX":
            # Not a floor to compare with the thrust: the mixer's raise, said in the row's note.
            if not row["default_suffices"]:
                checks.warnings.append(f"{name} is {value:g}: {row['note']}")
        elif row.get("bound") == "floor":
            if value > needed + PARAM_TOLERANCE:
                checks.warnings.append(
                    f"{name} is {value:g}: the plan's least thrust is {needed:g} of full; "
                    "those moments fly with more thrust than planned"
                )
        elif name == "ATC_RATE_P_MAX" and value == 0:
            checks.passed.append(f"{name} = 0 (no pitch-rate limit)")
        elif name == "PSC_ANGLE_MAX":
            tilt = float(plan["flight_stack_limits"]["needed"]["tilt_deg"])
            checks.check(
                value == 0 or value >= tilt,
                f"{name} = {value:g}",
                f"{name} is {value:g} deg, below the plan's {tilt:.1f} deg tilt: set it to 0 "
                "(use ANGLE_MAX)",
            )
        else:
            checks.check(
                value + PARAM_TOLERANCE >= needed,
                f"{name} = {value:g} >= {needed:g}",
                f"{name} is {value:g} {row['unit']} on the vehicle; the plan needs {needed:g} "
                f"(recommended {row['recommended']:g}{_range_note(row)}): set it, or the "
                "stack caps the setpoints",
            )


def _range_note(row: dict[str, Any]) -> str:
    if row.get("within_range", True):
        return ""
    return f"; beyond its documented range, up to {row['range_max']:g}"
