"""The cursor of a newest-first page, as plans and DEMs are listed: the last item's time and id.

A cursor is opaque to clients (base64 of ``created_at|id``); the store pages by
that pair (``server.store.rows.older_than``), so an item stored meanwhile never
shifts a page.
"""

from __future__ import annotations

import base64
import binascii
from datetime import datetime
from typing import Annotated

from fastapi import Query

from schemas import FieldError
from server.core.problems import validation_problem

Cursor = Annotated[
    str | None,
    Query(
        description="next_cursor of the previous page",
        examples=["MjAyNi0xMi0xNlQwODowMDowMFp8M2YyYzlhNmU"],
    ),
]
"""The ``cursor`` query of a listing."""


def encode_cursor(created_at: datetime, item_id: str) -> str:
    raw = f"{created_at.isoformat()}|{item_id}".encode()
    return base64.urlsafe_b64encode(raw).decode().rstrip("=")


def decode_cursor(cursor: str) -> tuple[datetime, str]:
    """The (created_at, id) of a cursor this service gave out; 422 at ``cursor`` otherwise."""
    try:
        raw = base64.urlsafe_b64decode(cursor + "=" * (-len(cursor) % 4)).decode()
        moment, item_id = raw.split("|", 1)
        return datetime.fromisoformat(moment), item_id
    except (ValueError, binascii.Error, UnicodeDecodeError):
        raise validation_problem(
            [
                FieldError(
                    loc="cursor",
                    message="is not a cursor this service gave out; "
                    "pass next_cursor from the previous page unchanged",
                    value=cursor,
                )
            ]
        ) from None
