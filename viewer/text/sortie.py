"""A sortie in words: its progress while planned, then the line covered, the rate, what
limits it, and each drop with its status (a drop that was not planned says why).

The words follow ``firedrop sortie``'s summary (firedrop/sortie_cli.py): the same figures,
drop numbers from 0 as the service gives them.
"""

from __future__ import annotations

import html

import schemas
from viewer.text.glossary import abbr, explained

STATUS_WORDS = {
    "complete": "every drop planned",
    "partial": "some drops not planned",
    "failed": "no drop planned",
}


def progress_text(job: schemas.SortieJob) -> str:
    """The job while its drops are planned: ``planning drops: 1 of 3 done``."""
    return f"planning drops: {job.drops_done} of {job.drops_total} done"


def rate_words(sortie: schemas.Sortie) -> str:
    """The line covered and the rate in words, as the command line prints them."""
    return (
        f"covered {sortie.covered_m:.0f} m of {sortie.line_length_m:.0f} m in "
        f"{sortie.duration_s:.0f} s: rate {sortie.rate_m_per_h:.0f} m/h"
    )


def headline(sortie: schemas.Sortie) -> str:
    planned = sum(d.status == "optimal" for d in sortie.drops)
    return (
        f"Sortie {sortie.status} ({STATUS_WORDS[sortie.status]}): {planned} of "
        f"{len(sortie.drops)} drops, {len(sortie.request.vehicles)} vehicles"
    )


def drop_words(drop: schemas.SortieDrop) -> str:
    """One drop: number, vehicle and trip, status, release time, and why not if not."""
    when = "" if drop.release_s is None else f", release at {drop.release_s:.0f} s"
    why = f": {drop.reason}" if drop.reason and drop.status != "optimal" else ""
    return (
        f"drop {drop.index} ({drop.vehicle}, trip {drop.trip}, {drop.along_m:.0f} m along) "
        f"{drop.status}{when}{why}"
    )


def drop_label(drop: schemas.SortieDrop) -> str:
    """A drop in the drop chooser: ``drop 1 (bravo): optimal``."""
    return f"drop {drop.index} ({drop.vehicle}): {drop.status}"


def sortie_rows(sortie: schemas.Sortie) -> list[tuple[str, str]]:
    """The summary's rows: (what, value) in words."""
    rows = [
        ("Sortie", headline(sortie)),
        ("Rate", rate_words(sortie)),
        ("Spacing", f"{sortie.spacing_m:.0f} m of line per drop"),
        ("Exposure", f"{sortie.exposure_s:.1f} s in the fire zone, summed over drops"),
        ("Limited by", sortie.limits.words),
    ]
    for timeline in sortie.timeline:
        rows.append(
            (
                timeline.vehicle,
                f"home at {timeline.end_s:.0f} s: transit {timeline.transit_s:.0f} s, drops "
                f"{timeline.manoeuvre_s:.0f} s, refill {timeline.refill_s:.0f} s",
            )
        )
    rows.append(("Id", sortie.id or "(none)"))
    return rows


def _label(what: str) -> str:
    """A row's label; the rate's carries its hover text."""
    return abbr("rate", what) if what == "Rate" else html.escape(what)


def _color(drop: schemas.SortieDrop) -> str:
    return "inherit" if drop.status == "optimal" else "#c01010"


def sortie_html(sortie: schemas.Sortie) -> str:
    """The summary table, then the drops; a drop not planned in red with its reason."""
    table = "".join(
        f'<tr><td style="padding-right:0.6em;vertical-align:top"><b>{_label(what)}</b></td>'
        f"<td>{explained(value)}</td></tr>"
        for what, value in sortie_rows(sortie)
    )
    drops = "".join(
        f'<li class="firedrop-sortie-drop" style="color:{_color(d)}">'
        f"{explained(drop_words(d))}</li>"
        for d in sortie.drops
    )
    return (
        f'<div class="firedrop-sortie" style="font-size:0.85em"><table>{table}</table>'
        f'<ul style="padding-left:1.2em;margin:0.4em 0">{drops}</ul></div>'
    )
