"""One log format for every firedrop process, uvicorn and viser: ``key=value`` lines (logfmt).

Every line starts ``ts=... level=... logger=... msg=...``; a record's extra
fields follow (``logger.info("...", extra={"fields": {"plan_id": ...}})``).
Values with spaces, quotes or ``=`` are JSON-quoted, so a line splits back
into its fields with ``parse_line``. ``configure`` (``firedrop serve``, the
viewer, the executor) sends every logger through one stderr handler: firedrop's
own, uvicorn's (started with ``log_config=None``) and viser's. It lives with the
contract because every process writes it and every reader parses it.
"""

from __future__ import annotations

import json
import logging
import re
import sys
from datetime import UTC, datetime
from typing import Any

THIRD_PARTY = ("uvicorn", "uvicorn.error", "uvicorn.access", "uvicorn.asgi", "viser", "websockets")
"""Loggers that install handlers of their own: theirs are removed, so they reach ours."""

_BARE = re.compile(r"[^\s\"=]+")
_FIELD = re.compile(r'(\w+)=("(?:[^"\\]|\\.)*"|\S*)')


def _value(value: Any) -> str:
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, float):
        text = repr(round(value, 3))
    elif isinstance(value, int | str):
        text = str(value)
    else:
        text = json.dumps(value, default=str)
    return text if _BARE.fullmatch(text) else json.dumps(text)


class KeyValueFormatter(logging.Formatter):
    """``ts=<UTC ISO 8601> level=<name> logger=<name> msg=<text>`` then the record's fields."""

    def format(self, record: logging.LogRecord) -> str:
        stamp = datetime.fromtimestamp(record.created, UTC).isoformat(timespec="milliseconds")
        fields: dict[str, Any] = {
            "ts": stamp.replace("+00:00", "Z"),
            "level": record.levelname.lower(),
            "logger": record.name,
            "msg": record.getMessage(),
        }
        fields.update(getattr(record, "fields", None) or {})
        if record.exc_info:
            fields["exc"] = self.formatException(record.exc_info)
        return " ".join(f"{key}={_value(v)}" for key, v in fields.items() if v is not None)


def parse_line(line: str) -> dict[str, str]:
    """The fields of one line written by ``KeyValueFormatter`` (quoted values unquoted)."""
    return {
        key: json.loads(raw) if raw.startswith('"') else raw for key, raw in _FIELD.findall(line)
    }


def configure(level: str = "info") -> None:
    """Every logger of the process to stderr in the one format, at ``level`` and above."""
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(KeyValueFormatter())
    logging.basicConfig(level=level.upper(), handlers=[handler], force=True)
    for name in THIRD_PARTY:
        third = logging.getLogger(name)
        third.handlers.clear()
        third.propagate = True
    # One line per HTTP call of the client would drown the messages that matter.
    logging.getLogger("httpx").setLevel(logging.WARNING)
