"""A plan's risk in words: the rows of the summary and the warning when contact is likely.

The figures are the plan's ``risk`` (docs/risk.md); the ground-contact
probability of any loop above the operator's threshold (default
:data:`CONTACT_THRESHOLD`, 1e-3) turns the box the warning colour.
"""

from __future__ import annotations

import schemas
from viewer.text.glossary import explained

CONTACT_THRESHOLD = 1e-3
"""Ground-contact probability above which the risk box warns, until the operator sets
another; the risk bound the Safety folder offers is the same number."""
WARNING_COLOR = "#c0392b"
CALM_COLOR = "#2e7d32"
LOOPS = (
    ("closed_loop", "Closed loop, impact trigger"),
    ("closed_loop_time_trigger", "Closed loop, clock"),
    ("open_loop", "Open loop, clock"),
)


def percent(share: float) -> str:
    return f"{100.0 * share:.2g} %" if 0.0 < share < 0.001 else f"{100.0 * share:.1f} %"


def probability(p: schemas.Probability) -> str:
    low, high = p.ci95
    return f"{percent(p.estimate)} (95 %: {percent(low)}-{percent(high)})"


def worst_contact(risk: schemas.Risk) -> tuple[str, float]:
    """The loop with the largest ground-contact estimate, and the estimate."""
    key = max(LOOPS, key=lambda item: getattr(risk, item[0]).ground_contact_probability.estimate)
    return key[1], getattr(risk, key[0]).ground_contact_probability.estimate


def warns(plan: schemas.Plan, threshold: float = CONTACT_THRESHOLD) -> bool:
    """Whether a loop's ground-contact probability passes ``threshold``."""
    return plan.risk is not None and worst_contact(plan.risk)[1] > threshold


def omission(plan: schemas.Plan, part: str) -> str | None:
    """Why the plan leaves ``part`` out (``risk``, ``conventional``), if it says so."""
    return next((o.reason for o in plan.omitted if o.part == part), None)


def not_assessed(plan: schemas.Plan) -> str:
    """Why a plan has no risk: left out (the deadline, a failure), or never asked."""
    reason = omission(plan, "risk")
    if reason is not None:
        return f"not assessed: {reason}"
    if plan.request.risk.samples == 0:
        return "not assessed (risk.samples = 0)"
    return "not assessed"


def risk_rows(plan: schemas.Plan) -> list[tuple[str, str]]:
    """(label, value) rows per loop: landing spread, CEP50/90, clearance p05, contact."""
    risk = plan.risk
    if risk is None:
        return [("Risk", not_assessed(plan))]
    rows = [("Monte Carlo", f"{risk.samples} samples, seed {risk.seed}")]
    for key, label in LOOPS:
        f: schemas.LoopFigures = getattr(risk, key)
        a, c = f.landing_along_m, f.landing_cross_m
        rows += [
            (
                label,
                f"landing {a.mean:+.2f} ± {a.std:.2f} m along, {c.mean:+.2f} ± {c.std:.2f} m "
                f"across; CEP50 {f.cep50_m:.2f} m, CEP90 {f.cep90_m:.2f} m",
            ),
            ("  clearance p05", f"{f.min_clearance_m.p05:.2f} m"),
            ("  ground contact", probability(f.ground_contact_probability)),
        ]
    return rows


def risk_html(plan: schemas.Plan, threshold: float = CONTACT_THRESHOLD) -> str:
    """The risk box of the summary; its border and headline warn above ``threshold``."""
    rows = risk_rows(plan)
    if plan.risk is None:
        headline, color = rows[0][1], "#777"
    else:
        label, worst = worst_contact(plan.risk)
        warn = worst > threshold
        color = WARNING_COLOR if warn else CALM_COLOR
        verdict = "⚠ ground contact likely" if warn else "ground contact unlikely"
        headline = f"{verdict}: {percent(worst)} ({label.lower()}; threshold {threshold:g})"
    cells = "".join(
        f"<tr><td style='padding-right:0.6em;white-space:nowrap'>{explained(k)}</td>"
        f"<td>{explained(v)}</td></tr>"
        for k, v in rows
    )
    return (
        f"<div class='firedrop-risk' data-warn='{str(warns(plan, threshold)).lower()}' "
        f"style='border-left:4px solid {color};padding:0.3em 0.6em;font-size:0.85em'>"
        f"<div class='firedrop-risk-headline' style='color:{color};font-weight:bold'>"
        f"{explained(headline)}</div><table>{cells}</table></div>"
    )
