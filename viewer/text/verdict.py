"""The verdict, large, at the top of the summary: go or no-go, with its reasons in words.

The verdict is the plan's own (``plan.verdict``, set when the service finishes a plan);
the viewer never judges one. A plan without one says "no verdict" plainly, in grey, so
no colour suggests a decision that was not made. The words are the command line's
(:mod:`firedrop.summary`), so the two never disagree.
"""

from __future__ import annotations

import html

import schemas
from firedrop.summary import reason_words, verdict_meaning, verdict_word
from viewer.text.glossary import abbr, explained

VERDICT_COLORS = {
    "GO": ("#1b7a35", "#e9f7ee"),
    "NO-GO": ("#b42318", "#fdecea"),
    "no verdict": ("#555555", "#f1f3f5"),
}
"""Text and background of each verdict."""


def verdict_state(plan: schemas.Plan) -> str:
    """``go``, ``no-go`` or ``none``: the ``data-verdict`` the browser tests read."""
    if plan.verdict is None:
        return "none"
    return "go" if plan.verdict.go else "no-go"


def verdict_html(plan: schemas.Plan) -> str:
    """The verdict as a large line and its reasons as a list."""
    verdict = None if plan.verdict is None else plan.verdict.model_dump(mode="json")
    word = verdict_word(verdict)
    color, background = VERDICT_COLORS[word]
    reasons = "".join(
        f"<li>{explained(reason_words(r))}</li>" for r in (verdict or {}).get("reasons") or []
    )
    listed = f'<ul style="margin:4px 0 0 1.2em;padding:0">{reasons}</ul>' if reasons else ""
    return (
        f'<div class="firedrop-verdict" data-verdict="{verdict_state(plan)}" '
        f'style="border:2px solid {color};background:{background};color:{color};'
        'border-radius:6px;padding:6px 10px;margin:0 0 8px 0">'
        f'<div style="font-size:1.9em;font-weight:800;letter-spacing:0.04em">'
        f"{abbr('verdict', word.upper())}</div>"
        f'<div style="font-size:0.9em;font-weight:600">{html.escape(verdict_meaning(verdict))}'
        f"</div>{listed}</div>"
    )
