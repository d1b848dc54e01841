"""A plan as the operator's summary, and two plans side by side.

Figures are rounded for reading, not for computing: headings and distances to
0.1, times to 0.01 s, each with its unit. The rows are plain (label, value) pairs
so the browser test can check what the page shows against the plan the API
returns; :func:`summary_html` lays them out under the verdict, every symbol with
its hover text (:mod:`viewer.text.glossary`), and greys them out when the plan is
not for the current inputs. The plan's id comes last: it identifies, it decides
nothing.
"""

from __future__ import annotations

import html
from collections.abc import Sequence

import schemas
from firedrop.summary import abort_gate_words, release_speed_words
from viewer.text.glossary import GLOSSARY, explained
from viewer.text.safety import safety_rows
from viewer.text.verdict import verdict_html


def degrees(value: float | None) -> str:
    return "-" if value is None else f"{value:.1f}°"


def metres(value: float | None) -> str:
    return "-" if value is None else f"{value:.1f} m"


def speed(value: float | None) -> str:
    return "-" if value is None else f"{value:.1f} m/s"


def seconds(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f} s"


def peak_speed(plan: schemas.Plan) -> str:
    """Peak horizontal speed against v_nd, the level-flight limit (the paper's headline gain)."""
    peak = plan.peak_horizontal_speed_mps
    if peak is None:
        return "-"
    v_nd = plan.envelope.loaded.v_nd_mps
    if plan.speed_gain is None or v_nd is None:
        return f"{speed(peak)} horizontal"
    gain_percent = (plan.speed_gain - 1.0) * 100.0
    side = "above" if gain_percent >= 0 else "below"
    return (
        f"{speed(peak)} horizontal, {abs(gain_percent):.0f} % {side} v_nd ({speed(v_nd)}, "
        "the fastest level flight loaded)"
    )


def release_failure(plan: schemas.Plan) -> str:
    """What happens if the payload does not leave: the paper's 7th test."""
    if plan.verification is None:
        return "-"
    failure = plan.verification.release_failure
    if not failure.hits_terrain:
        return f"recovers (clearance {metres(failure.min_clearance_m)})"
    when = "" if failure.impact_time_s is None else f" at t = {seconds(failure.impact_time_s)}"
    how = "" if failure.impact_speed_mps is None else f", {speed(failure.impact_speed_mps)}"
    return f"⚠ crashes{when}{how}"


def solve(plan: schemas.Plan) -> str:
    s = plan.solver
    warm = ", warm start" if s.warm_started else ""
    service = "" if plan.timings is None else f"; {plan.timings.total_ms:.0f} ms in the service"
    return f"{s.wall_ms:.0f} ms ({s.iterations} iterations, {s.solves} solves{warm}){service}"


def heading(plan: schemas.Plan) -> str:
    """The approach's compass heading."""
    if plan.heading_deg is None:
        return "-"
    return f"{degrees(plan.heading_deg)} (compass, clockwise from north)"


def summary_rows(plan: schemas.Plan) -> list[tuple[str, str]]:
    """The figures of the summary panel, in reading order; the plan's id last."""
    rows = [("Status", plan.status if not plan.reason else f"{plan.status}: {plan.reason}")]
    rows.append(("Heading", heading(plan)))
    release = plan.release
    if release is not None:
        rows.append(("Abort gate", abort_gate_text(plan)))
        rows += [
            ("Release height", f"{metres(release.height_above_terrain_m)} above terrain"),
            ("Release distance", f"{metres(release.horizontal_distance_m)} to target"),
            ("Release speed", release_speed_words(release.velocity_mps)),
            ("Release time", f"t_rel {seconds(release.time_s)}"),
            ("Fall time", f"t_ff {seconds(release.fall_time_s)}"),
        ]
    rows.append(("Peak speed", peak_speed(plan)))
    if plan.footprint is not None and plan.request.payload.release.model != "immediate":
        f = plan.footprint
        rows.append(
            ("Footprint", f"{metres(f.length_m)} long, spread {metres(f.spread_m)}, aim {f.aim}")
        )
    v = plan.verification
    if v is not None:
        limit = plan.request.constraints.min_clearance_m
        rows += [
            ("Miss distance", f"{v.miss_distance_m:.2f} m (verified by re-flight)"),
            ("Min clearance", f"{metres(v.min_clearance_m)} (limit {metres(limit)})"),
            ("Release failure", release_failure(plan)),
        ]
    if plan.status == "optimal":
        rows += safety_rows(plan)
    rows.append(("Solve time", solve(plan)))
    rows.append(("Plan", f"{plan.id or '(unsaved)'}"))
    if plan.replanned_from:
        rows.append(("Re-planned from", plan.replanned_from))
    return rows


def abort_gate_text(plan: schemas.Plan) -> str:
    """Where the drop can last be called off (the command line's words)."""
    gate = plan.abort_gate
    return abort_gate_words(None if gate is None else gate.model_dump())


ROW_TERMS = {
    "Abort gate": "abort gate",
    "Release speed": "release speed",
    "Release time": "t_rel",
    "Fall time": "t_ff",
    "Miss distance": "miss",
    "Min clearance": "h_min",
    "Release failure": "stuck payload",
    "Stuck-payload failsafe": "failsafe",
    "Conventional drop": "conventional drop",
}
"""The summary labels whose hover text is a glossary entry."""


def _label_cell(label: str) -> str:
    term = ROW_TERMS.get(label)
    title = "" if term is None else f' title="{html.escape(GLOSSARY[term], quote=True)}"'
    return f'<td class="firedrop-figure"{title}>{html.escape(label)}</td>'


STALE_STYLE = "opacity:0.45;filter:grayscale(1)"
"""How a plan that is not for the current inputs looks: greyed out."""


def summary_html(plan: schemas.Plan, stale: str | None = None) -> str:
    """The summary panel: the verdict, large, then the figures with their hover texts.

    ``stale``: why the plan shown is not for the current inputs; the panel says so on
    top and greys the plan out (verdict included: it is the old plan's).
    """
    rows = "".join(
        f"<tr>{_label_cell(label)}<td>{explained(value)}</td></tr>"
        for label, value in summary_rows(plan)
    )
    table = (
        f'<table class="firedrop-summary" data-plan-id="{html.escape(str(plan.id))}" '
        'style="font-size:0.85em;border-collapse:collapse">'
        "<thead><tr><th style='text-align:left'>Figure</th>"
        "<th style='text-align:left'>Value</th></tr></thead>"
        f"<tbody>{rows}</tbody></table>"
    )
    body = verdict_html(plan) + table
    if stale is None:
        return f'<div class="firedrop-current">{body}</div>'
    return (
        f'<div class="firedrop-stale-note" role="alert" style="border:2px dashed #777;'
        'padding:4px 8px;margin-bottom:6px;font-weight:700;color:#444">'
        f"NOT THE CURRENT INPUTS: {html.escape(stale)}</div>"
        f'<div class="firedrop-stale" style="{STALE_STYLE}">{body}</div>'
    )


def _table(header: tuple[str, ...], rows: Sequence[tuple[str, ...]]) -> str:
    def line(cells: tuple[str, ...]) -> str:
        return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"

    return "\n".join([line(header), line(tuple("---" for _ in header)), *map(line, rows)])


def request_rows(plan: schemas.Plan) -> list[tuple[str, str]]:
    """What the plan was asked for: the inputs an operator changes between two plans."""
    q = plan.request
    wind, slope = q.environment.wind, q.environment.terrain
    if q.constraints.heading_deg is not None:
        rule = f"fixed {degrees(q.constraints.heading_deg)}"
    elif q.constraints.heading_sector_deg is not None:
        sector = q.constraints.heading_sector_deg
        rule = f"sector {degrees(sector.min_deg)} to {degrees(sector.max_deg)}"
    else:
        rule = "free"
    return [
        ("Wind", f"{speed(wind.speed_mps)} from {degrees(wind.from_bearing_deg)}"),
        ("Terrain", f"{slope.grade_percent:.0f} % up {degrees(slope.uphill_bearing_deg)}"),
        ("Payload", f"{q.payload.mass_kg:.2f} kg, {q.payload.release.model}"),
        ("Start", f"{metres(q.start.distance_m)} back, {metres(q.start.altitude_m)} up"),
        ("Heading rule", rule),
    ]


def comparison_rows(a: schemas.Plan, b: schemas.Plan) -> list[tuple[str, str, str]]:
    """Two plans row by row: first what was asked, then what came out (no plan ids)."""
    rows_a = dict(request_rows(a) + summary_rows(a))
    rows_b = dict(request_rows(b) + summary_rows(b))
    labels = list(rows_a) + [k for k in rows_b if k not in rows_a]
    skip = {"Plan", "Re-planned from"}
    return [(k, rows_a.get(k, "-"), rows_b.get(k, "-")) for k in labels if k not in skip]


def comparison_markdown(a: schemas.Plan, b: schemas.Plan) -> str:
    """Two plans side by side, as a Markdown table headed by their ids."""
    return _table(("", f"A: {a.id}", f"B: {b.id}"), comparison_rows(a, b))


DIFFERS_BACKGROUND = "rgba(255, 196, 0, 0.28)"
"""Amber behind a row whose A and B differ."""


def comparison_html(a: schemas.Plan, b: schemas.Plan, label_a: str, label_b: str) -> str:
    """Two plans side by side under their short labels, the rows that differ highlighted.

    Each differing row has the class ``firedrop-differs``; the ids are in a
    footnote, where a 32-character id does not push column B off the panel.
    """

    def cell(text: str, tag: str = "td") -> str:
        return f'<{tag} style="padding:2px 6px;text-align:left">{html.escape(text)}</{tag}>'

    lines = []
    for name, value_a, value_b in comparison_rows(a, b):
        differs = value_a != value_b
        style = f' class="firedrop-differs" style="background:{DIFFERS_BACKGROUND}"'
        lines.append(
            f"<tr{style if differs else ''}>{cell(name)}{cell(value_a)}{cell(value_b)}</tr>"
        )
    header = cell("", "th") + cell(f"A: {label_a}", "th") + cell(f"B: {label_b}", "th")
    return (
        '<table class="firedrop-compare" style="font-size:0.8em;border-collapse:collapse">'
        f"<thead><tr>{header}</tr></thead><tbody>{''.join(lines)}</tbody></table>"
        f'<div style="font-size:0.7em;opacity:0.7">A: {html.escape(str(a.id))}<br>'
        f"B: {html.escape(str(b.id))}<br>Highlighted: the rows that differ.</div>"
    )
