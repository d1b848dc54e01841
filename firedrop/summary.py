"""A plan on one screen: what ``firedrop plan`` prints for a crew (the JSON is the record).

The verdict first (go or no-go, with its reasons in words, or plainly "no verdict"
when the plan carries none), then status and heading, the release, the abort gate,
the verification and, when the plan has them, the risk figures (docs/risk.md): per
loop and trigger the landing's mean and spread along and across the heading, CEP50
and CEP90 (the circles holding 50 % and 90 % of the landings), the clearance's 5th
percentile and the ground-contact probability with its 95 % interval. Every symbol
is in docs/glossary.md.

The words of the verdict, the release speed and the abort gate are defined here once;
the viewer's summary uses the same functions.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

LOOPS = (
    ("open_loop", "open loop, clock"),
    ("closed_loop", "closed loop, impact"),
    ("closed_loop_time_trigger", "closed loop, clock"),
)
"""The risk's loops in print order, with their labels."""


GLOSSARY = "docs/glossary.md"
"""Where every symbol of the summaries is explained."""


def verdict_word(verdict: Mapping[str, Any] | None) -> str:
    """GO, NO-GO, or "no verdict" when the plan carries none (the planner judged none)."""
    if verdict is None:
        return "no verdict"
    return "GO" if verdict.get("go") else "NO-GO"


def verdict_meaning(verdict: Mapping[str, Any] | None) -> str:
    """What the verdict asks of the crew, in a few words."""
    if verdict is None:
        return "this plan carries no go / no-go: judge it from the figures below"
    return "fly this plan" if verdict.get("go") else "do not fly this plan"


def reason_words(reason: Mapping[str, Any]) -> str:
    """One reason of a verdict: its words, then the figure, its value and the threshold."""
    figures = [f"{reason['figure']} {_figure(reason.get('value'))}"]
    if reason.get("threshold") is not None:
        figures.append(f"threshold {_figure(reason['threshold'])}")
    return f"{reason['words']} ({', '.join(figures)})"


def _figure(value: Any) -> str:
    if isinstance(value, bool) or value is None:
        return {True: "yes", False: "no", None: "-"}[value]
    if isinstance(value, float):
        return f"{value:.3g}"
    return str(value)


def verdict_lines(name: str, plan: Mapping[str, Any]) -> list[str]:
    """The verdict, large: a ruled line, then each reason indented."""
    verdict = plan.get("verdict")
    head = f"{name}: {verdict_word(verdict).upper()}: {verdict_meaning(verdict)}"
    lines = ["=" * len(head), head, "=" * len(head)]
    for reason in (verdict or {}).get("reasons") or []:
        lines.append(f"  - {reason_words(reason)}")
    return lines


def release_speed_words(velocity_mps: list[float]) -> str:
    """The release speed (|v| over the ground, ``schemas.release_speed_mps``) with its
    horizontal and vertical parts, e.g. ``16.4 m/s over the ground (15.1 m/s horizontal,
    6.3 m/s down)``."""
    from schemas import release_speed_mps

    east, north, up = velocity_mps
    horizontal = (east * east + north * north) ** 0.5
    vertical = f"{abs(up):.1f} m/s {'down' if up < 0 else 'up'}"
    return (
        f"{release_speed_mps(velocity_mps):.1f} m/s over the ground "
        f"({horizontal:.1f} m/s horizontal, {vertical})"
    )


def abort_gate_words(gate: Mapping[str, Any] | None) -> str:
    """Where the drop can last be called off, or why it cannot be."""
    if gate is None:
        return "none: not even the start's pull-out keeps the clearance"
    east, north, _ = gate["position_m"]
    out = (east * east + north * north) ** 0.5
    return (
        f"at {gate['time_s']:.2f} s, {gate['height_m']:.1f} m above the terrain, {out:.1f} m "
        f"before the target (called off there, the loaded pull-out keeps "
        f"{gate['pull_out_min_clearance_m']:.1f} m); after it the drop is committed"
    )


def plan_line(name: str, plan: Mapping[str, Any]) -> str:
    """One line per plan: verdict, status, heading, release, miss, clearance, solve time."""
    solver = plan.get("solver") or {}
    took = f"solved in {solver['wall_ms'] / 1e3:.2f} s" if "wall_ms" in solver else ""
    verdict = verdict_word(plan.get("verdict"))
    if plan["status"] != "optimal":
        return f"{name}: {verdict}, {plan['status']} ({plan.get('reason')})" + (
            f", {took}" if took else ""
        )
    release, check = plan["release"], plan.get("verification") or {}
    parts = [
        f"{name}: {verdict}, optimal",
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
    """The summary of ``plan`` (a ``schemas.Plan`` as a dict), headed by ``name``: the
    verdict first."""
    lines = verdict_lines(name, plan) + [f"{name}: {plan['status']}" + _headline(plan)]
    if plan["status"] != "optimal":
        lines.append(f"  {plan.get('reason')}")
        return "\n".join(lines)
    lines += _release_lines(plan)
    risk = plan.get("risk")
    lines += risk_lines(risk) if risk else [f"  risk        {_no_risk(plan)}"]
    for left_out in plan.get("omitted") or []:
        if left_out["part"] != "risk":
            lines.append(f"  omitted     {left_out['part']}: {left_out['reason']}")
    lines.append(f"  symbols     {GLOSSARY}")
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
    lines = [
        f"  release     at {release['time_s']:.2f} s, {release['height_above_terrain_m']:.1f} m "
        f"above the terrain, {release['horizontal_distance_m']:.1f} m out, "
        f"{release_speed_words(release['velocity_mps'])}; falls {release['fall_time_s']:.2f} s",
        f"  abort gate  {abort_gate_words(plan.get('abort_gate'))}",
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
