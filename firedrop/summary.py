"""A plan on one screen: what ``firedrop plan`` prints for a crew (the JSON is the record).

The go/no-go verdict first (``plan.verdict``, one line per check), then status and
heading, the release, the verification and, when the plan has them, the risk figures
(docs/risk.md): per loop and trigger the landing's mean and spread along and across the
heading, CEP50 and CEP90, the clearance's 5th percentile and the ground-contact
probability with its 95 % interval.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from flight.verdict import verdict

LOOPS = (
    ("open_loop", "open loop, clock"),
    ("closed_loop", "closed loop, impact"),
    ("closed_loop_time_trigger", "closed loop, clock"),
)
"""The risk's loops in print order, with their labels."""


def go_word(plan: Mapping[str, Any]) -> str:
    """GO or NO-GO: the plan's verdict (worked out from the plan when it has none)."""
    decided = plan.get("verdict") or verdict(plan)
    return "GO" if decided["go"] else "NO-GO"


def plan_line(name: str, plan: Mapping[str, Any]) -> str:
    """One line per plan: verdict, status, heading, release, miss, clearance and solve time."""
    solver = plan.get("solver") or {}
    took = f"solved in {solver['wall_ms'] / 1e3:.2f} s" if "wall_ms" in solver else ""
    word = go_word(plan)
    if plan["status"] != "optimal":
        failed = f"{name}: {word}, {plan['status']} ({plan.get('reason')})"
        return failed + (f", {took}" if took else "")
    release, check = plan["release"], plan.get("verification") or {}
    parts = [
        f"{name}: {word}, optimal",
        f"heading {plan['heading_deg']:.1f} deg",
        f"release at {release['time_s']:.2f} s {release['height_above_terrain_m']:.1f} m up",
    ]
    if check:
        parts += [
            f"miss {check['miss_distance_m']:.2f} m",
            f"clearance {check['min_clearance_m']:.2f} m",
        ]
    return ", ".join(parts + ([took] if took else []))


def plan_summary(name: str, plan: Mapping[str, Any]) -> str:
    """The summary of ``plan`` (a ``schemas.Plan`` as a dict), headed by ``name``."""
    lines = [f"{name}: {go_word(plan)}, {plan['status']}" + _headline(plan)]
    if plan["status"] != "optimal":
        lines.append(f"  {plan.get('reason')}")
        return "\n".join(lines)
    reasons = (plan.get("verdict") or verdict(plan))["reasons"]
    lines += [f"  {'verdict' if i == 0 else '':11} {r}" for i, r in enumerate(reasons)]
    lines += _release_lines(plan)
    risk = plan.get("risk")
    lines += risk_lines(risk) if risk else [f"  risk        {_no_risk(plan)}"]
    for left_out in plan.get("omitted") or []:
        if left_out["part"] != "risk":
            lines.append(f"  omitted     {left_out['part']}: {left_out['reason']}")
    return "\n".join(lines)


def _no_risk(plan: Mapping[str, Any]) -> str:
    """Why a plan has no risk figures: the reason it gives, else that none were asked."""
    for left_out in plan.get("omitted") or []:
        if left_out["part"] == "risk":
            return str(left_out["reason"])
    return "not assessed (risk.samples = 0)"


def _headline(plan: Mapping[str, Any]) -> str:
    if plan.get("heading_deg") is None:
        return ""
    cost = plan.get("cost") or {}
    return f", heading {plan['heading_deg']:.1f} deg, cost {cost.get('total', float('nan')):.2f}"


def _release_lines(plan: Mapping[str, Any]) -> list[str]:
    release, check = plan["release"], plan.get("verification") or {}
    limit = plan["request"]["constraints"]["min_clearance_m"]
    speed = sum(v * v for v in release["velocity_mps"]) ** 0.5
    lines = [
        f"  release     at {release['time_s']:.2f} s, {release['height_above_terrain_m']:.1f} m "
        f"above the terrain, {release['horizontal_distance_m']:.1f} m out, {speed:.1f} m/s; "
        f"falls {release['fall_time_s']:.2f} s"
    ]
    if check:
        stuck = "survives" if check["survives_release_failure"] else "hits the terrain"
        lines.append(
            f"  verified    miss {check['miss_distance_m']:.3f} m, clearance "
            f"{check['min_clearance_m']:.2f} m (limit {limit:g} m); stuck payload {stuck}"
        )
    return lines


def risk_lines(risk: Mapping[str, Any]) -> list[str]:
    """The risk figures as a small table, one row per loop and trigger."""
    took = f", {risk['wall_ms'] / 1e3:.2f} s" if risk.get("wall_ms") is not None else ""
    lines = [
        f"  risk        {risk['samples']} samples, seed {risk['seed']}{took} "
        "(landing from the target, m; along the heading / across, left)",
        f"    {'':20} {'along mean/std':>15} {'across mean/std':>16} {'CEP50':>6} {'CEP90':>6}"
        f" {'clear p05':>9}  ground contact [95 % CI]",
    ]
    for key, label in LOOPS:
        lines.append(f"    {label:20} {_loop_row(risk[key])}")
    return lines


def _loop_row(f: Mapping[str, Any]) -> str:
    along, across = f["landing_along_m"], f["landing_cross_m"]
    contact = f["ground_contact_probability"]
    low, high = contact["ci95"]
    return (
        f"{along['mean']:+6.2f} / {along['std']:5.2f} {across['mean']:+7.2f} / {across['std']:5.2f}"
        f" {f['cep50_m']:6.2f} {f['cep90_m']:6.2f} {f['min_clearance_m']['p05']:9.2f}  "
        f"{_percent(contact['estimate'])} [{_percent(low)}, {_percent(high)}]"
    )


def _percent(share: float) -> str:
    return f"{100.0 * share:.1f} %"
