"""A plan as the operator's summary, and two plans side by side.

Figures are rounded for reading, not for computing: headings and distances to
0.1, times to 0.01 s. The rows are plain (label, value) pairs so the browser
test can check what the page shows against the plan the API returns.
"""

from __future__ import annotations

import html
import math
from collections.abc import Sequence

import schemas
from viewer.text.safety import safety_rows


def degrees(value: float | None) -> str:
    return "-" if value is None else f"{value:.1f}°"


def metres(value: float | None) -> str:
    return "-" if value is None else f"{value:.1f} m"


def speed(value: float | None) -> str:
    return "-" if value is None else f"{value:.1f} m/s"


def seconds(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f} s"


def horizontal_speed(velocity_mps: list[float]) -> float:
    return math.hypot(velocity_mps[0], velocity_mps[1])


def peak_speed(plan: schemas.Plan) -> str:
    """Peak horizontal speed against v_nd, the level-flight limit (the paper's headline gain)."""
    peak = plan.peak_horizontal_speed_mps
    if peak is None:
        return "-"
    v_nd = plan.envelope.loaded.v_nd_mps
    if plan.speed_gain is None or v_nd is None:
        return speed(peak)
    gain_percent = (plan.speed_gain - 1.0) * 100.0
    return f"{speed(peak)} = {plan.speed_gain:.2f} v_nd ({gain_percent:+.0f} %, v_nd {speed(v_nd)})"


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


def summary_rows(plan: schemas.Plan) -> list[tuple[str, str]]:
    """The figures of the summary panel, in reading order."""
    rows = [("Plan", f"{plan.id or '(unsaved)'}")]
    if plan.replanned_from:
        rows.append(("Re-planned from", plan.replanned_from))
    rows.append(("Status", plan.status if not plan.reason else f"{plan.status}: {plan.reason}"))
    rows.append(("Heading", degrees(plan.heading_deg)))
    release = plan.release
    if release is not None:
        rows += [
            ("Release height", f"{metres(release.height_above_terrain_m)} above terrain"),
            ("Release distance", f"{metres(release.horizontal_distance_m)} to target"),
            ("Release speed", f"{speed(horizontal_speed(release.velocity_mps))} horizontal"),
            ("Release time", seconds(release.time_s)),
            ("Fall time", seconds(release.fall_time_s)),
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
    return rows


def _table(header: tuple[str, ...], rows: Sequence[tuple[str, ...]]) -> str:
    def line(cells: tuple[str, ...]) -> str:
        return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"

    return "\n".join([line(header), line(tuple("---" for _ in header)), *map(line, rows)])


def summary_markdown(plan: schemas.Plan) -> str:
    """The summary panel: a two-column table, and the envelope's note below it."""
    return _table(("Figure", "Value"), summary_rows(plan)) + f"\n\n*{plan.envelope.note}*"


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
    return [(k, rows_a.get(k, "-"), rows_b.get(k, "-")) for k in labels if k != "Plan"]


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
