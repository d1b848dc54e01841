"""Parameter files for what ``limits`` recommends: QGC ``.params`` (PX4), ``.parm`` (ArduPilot).

QGroundControl's parameter file: ``#`` comment lines, then one tab-separated
line per parameter ``vehicle-id, component-id, name, value, type`` with the
MAV_PARAM_TYPE (9 = REAL32, 6 = INT32). ArduPilot's ``.parm`` (Mission
Planner, MAVProxy ``param load``): ``NAME,VALUE`` lines, ``#`` comments.
Only parameters whose default does not suffice are written; one beyond its
range is written at the range's end with a comment saying the plan needs more.
"""

from __future__ import annotations

from typing import Any

from flight.samples import ExportError
from flight.stacks.limits import flight_stack_limits

MAV_PARAM_TYPE_INT32 = 6
MAV_PARAM_TYPE_REAL32 = 9
INTEGER_PARAMETERS = {"ANGLE_MAX", "GRIP_ENABLE", "PD_GRIPPER_EN"}


def _changes(plan: dict[str, Any], stack: str) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    limits = plan.get("flight_stack_limits") or flight_stack_limits(plan)
    if limits is None:
        raise ExportError(
            "trajectory", f"plan is {plan.get('status')}: it has no trajectory to set limits for"
        )
    section = limits[stack]
    return section, [r for r in section["parameters"] if not r["default_suffices"]]


def _comments(plan: dict[str, Any], section: dict[str, Any], rows: list[dict]) -> list[str]:
    lines = [
        f"# firedrop plan {plan.get('id')}: parameters for {section['release']}, {section['mode']}",
    ]
    gate = plan.get("abort_gate")
    if gate is not None:
        lines.append(
            f"# abort gate: the drop can be called off until t = {gate['time_s']:.2f} s, "
            f"{gate['height_m']:.1f} m above the terrain; after it the drop is committed"
        )
    for r in rows:
        if not r["within_range"] and r.get("bound") == "floor":
            lines.append(
                f"# WARNING {r['name']}: the plan needs {r['needed']:g} {r['unit']}, below "
                f"its range ({r['range_min']:g}): the thrust will be held up to it"
            )
        elif not r["within_range"]:
            lines.append(
                f"# WARNING {r['name']}: the plan needs {r['needed']:g} {r['unit']}, above "
                f"its range ({r['range_max']:g}): the setpoints will be capped"
            )
    return lines


def px4_params(plan: dict[str, Any]) -> str:
    """QGC ``.params`` text for PX4 (vehicle 1, component 1)."""
    section, rows = _changes(plan, "px4")
    lines = _comments(plan, section, rows)
    lines.append("# Vehicle-Id Component-Id Name Value Type")
    for r in rows:
        kind = MAV_PARAM_TYPE_INT32 if r["name"] in INTEGER_PARAMETERS else MAV_PARAM_TYPE_REAL32
        lines.append(f"1\t1\t{r['name']}\t{r['recommended']:.6f}\t{kind}")
    return "\n".join(lines) + "\n"


def ardupilot_parm(plan: dict[str, Any]) -> str:
    """ArduPilot ``.parm`` text: ``NAME,VALUE`` lines."""
    section, rows = _changes(plan, "ardupilot")
    lines = _comments(plan, section, rows)
    for r in rows:
        value = r["recommended"]
        text = f"{int(round(value))}" if r["name"] in INTEGER_PARAMETERS else f"{value:g}"
        lines.append(f"{r['name']},{text}")
    return "\n".join(lines) + "\n"
