"""A sortie request refused for a rule that needs several fields: the field, the value, the
limit and what to change, worded as ``schemas.FieldError`` is."""

from __future__ import annotations

from typing import Any


class SortieInputError(ValueError):
    """``loc`` names the field (a rule of ``schemas.CROSS_FIELD_RULES``); ``message`` says
    what is wrong and what to change; ``value`` and ``limit`` echo the figures."""

    def __init__(self, loc: str, message: str, value: Any = None, limit: Any = None):
        super().__init__(f"{loc}: {message}")
        self.loc = loc
        self.message = message
        self.value = value
        self.limit = limit
