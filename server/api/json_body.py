"""Request bodies read as strict JSON: no duplicate keys, no lone surrogates, key check first.

``StrictJsonRoute`` is the route class of every router with a body. Before
FastAPI reads the body it checks the API key of a write (so an anonymous
client cannot make the service parse anything), then parses the body with
:func:`parse_json`. A refusal is a ``json.JSONDecodeError``, which FastAPI
turns into the usual 422 problem at ``body``.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Coroutine
from typing import Any

from fastapi import Request, Response
from fastapi.routing import APIRoute

from server.api.deps import check_api_key, require_key


def _object(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """One JSON object; a key given twice is refused (``json`` would keep the last)."""
    result: dict[str, Any] = {}
    for key, value in pairs:
        if key in result:
            raise ValueError(
                f"the key '{_printable(key)}' appears twice in one object; give each key once "
                "(JSON readers disagree on which one counts)"
            )
        result[key] = value
    return result


def _printable(text: str) -> str:
    return text.encode("utf-8", "backslashreplace").decode("utf-8")[:80]


def _check_text(node: Any) -> None:
    """Refuse a string or key holding a lone UTF-16 surrogate: it is not Unicode text."""
    stack = [node]
    while stack:
        item = stack.pop()
        if isinstance(item, str):
            try:
                item.encode("utf-8")
            except UnicodeEncodeError:
                raise ValueError(
                    f"the string '{_printable(item)}' holds a lone UTF-16 surrogate escape "
                    "(\\ud800-\\udfff without its pair), which is not text; send UTF-8 text"
                ) from None
        elif isinstance(item, dict):
            stack.extend(item.keys())
            stack.extend(item.values())
        elif isinstance(item, list):
            stack.extend(item)


def _number(text: str) -> float | int:
    """A JSON number with a fraction part: ``40.0`` is the whole number 40, as JSON Schema
    has it (strict float fields take whole numbers; strict int fields refuse 12.5)."""
    value = float(text)
    return int(value) if value.is_integer() and abs(value) < 2**53 else value


def parse_json(body: bytes) -> Any:
    """The JSON value of ``body``; ``json.JSONDecodeError`` with a reason if it is not one."""
    text = body.decode("utf-8", "replace")
    try:
        value = json.loads(text, object_pairs_hook=_object, parse_float=_number)
        _check_text(value)
    except json.JSONDecodeError:
        raise
    except (ValueError, RecursionError) as exc:
        # Too deep, a number with thousands of digits, a duplicate key, a lone surrogate.
        reason = str(exc) if isinstance(exc, ValueError) else "it is nested too deeply"
        if "integer string conversion" in reason:
            reason = "a number has thousands of digits; no field takes one that long"
        raise json.JSONDecodeError(reason, text, 0) from None
    return value


class StrictJsonRequest(Request):
    async def json(self) -> Any:
        if not hasattr(self, "_json"):
            self._json = parse_json(await self.body())
        return self._json


class StrictJsonRoute(APIRoute):
    """A route whose body is strict JSON, and whose writes check the key before reading it."""

    def get_route_handler(self) -> Callable[[Request], Coroutine[Any, Any, Response]]:
        handler = super().get_route_handler()
        writes = any(d.dependency is require_key for d in self.dependencies)

        async def strict_handler(request: Request) -> Response:
            if writes:
                check_api_key(request.app.state.settings, request.headers)
            return await handler(StrictJsonRequest(request.scope, request.receive))

        return strict_handler
