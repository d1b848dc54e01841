"""Writing the value of a viser input, typed.

viser's ``value`` setter does not follow its getter directly, so type checkers
take the property for read-only; this is the one place that says otherwise.
"""

from __future__ import annotations

from typing import Any, TypeVar

import viser

T = TypeVar("T")


def set_value(handle: viser.GuiInputHandle[T], value: T) -> None:
    """``handle.value = value``: sent to every browser, and the handle's callbacks run."""
    target: Any = handle
    target.value = value
