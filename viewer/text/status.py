"""The status line under the Plan button: what happened, in the service's own words.

The service's messages say what was wrong, the limit and what to change; the
viewer shows them exactly as they came (HTML-escaped, line breaks kept), in a
box whose colour says how bad it is.
"""

from __future__ import annotations

import html
from typing import Any, Literal

from pydantic import ValidationError

from schemas import field_errors

Tone = Literal["error", "warning", "info"]

_COLORS: dict[Tone, tuple[str, str]] = {
    "error": ("#d9480f", "#fff4e6"),
    "warning": ("#e8a317", "#fff9db"),
    "info": ("#1c7ed6", "#e7f5ff"),
}
"""Border and background of each tone."""


def alert(text: str, tone: Tone = "error") -> str:
    """An HTML box that shows ``text`` exactly as given (escaped, line breaks kept).

    An error is an ARIA ``alert``, the rest a ``status``; the class
    ``firedrop-<tone>`` lets the browser tests find it.
    """
    border, background = _COLORS[tone]
    return (
        f'<div role="{"alert" if tone == "error" else "status"}" class="firedrop-{tone}" '
        f'style="border-left:4px solid {border};background:{background};'
        "padding:6px 8px;margin:2px 0;white-space:pre-wrap;font-size:0.82em;"
        f'color:#222;overflow-wrap:anywhere">{html.escape(text)}</div>'
    )


def validation_text(exc: ValidationError, data: Any = None) -> str:
    """Why the controls make no valid request: one ``field: message`` line per error,
    worded as the service and the CLI word it (``schemas.field_errors``)."""
    lines = ["The inputs do not make a valid request:"]
    for err in field_errors(exc.errors(), data):
        lines.append(f"  {err.loc}: {err.message}")
    return "\n".join(lines)
