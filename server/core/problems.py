"""RFC 9457 problem details: the one shape of every 4xx and 5xx answer.

``ServiceError`` is raised anywhere in the service with a status, a title an
operator understands and a detail saying what to change; ``install`` turns it,
FastAPI's validation errors, Starlette's HTTP errors and any unexpected
exception into ``application/problem+json`` built from ``schemas.Problem``.
No stack trace ever leaves the process: unexpected errors are logged here and
answered with a generic 500.
"""

from __future__ import annotations

import logging
import math
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

from schemas import FieldError, Problem

log = logging.getLogger("firedrop.server")

PROBLEM_MEDIA_TYPE = "application/problem+json"

_TITLES = {
    400: "Bad request",
    401: "API key required",
    403: "Forbidden",
    404: "Not found",
    405: "Method not allowed",
    406: "Not acceptable",
    409: "Conflict",
    413: "Request body too large",
    415: "Unsupported media type",
    422: "Invalid request",
    500: "Internal error",
    501: "Not implemented",
    503: "Service unavailable",
    504: "Deadline exceeded",
    507: "Plan store full",
}


class ServiceError(Exception):
    """An answer that is not a success, with everything the problem needs."""

    def __init__(
        self,
        status: int,
        detail: str,
        *,
        title: str | None = None,
        slug: str | None = None,
        errors: list[FieldError] | None = None,
        headers: dict[str, str] | None = None,
        extensions: dict[str, Any] | None = None,
    ):
        super().__init__(detail)
        self.status = status
        self.title = title or _TITLES.get(status, "Error")
        self.detail = detail
        self.slug = slug
        self.errors = errors or []
        self.headers = headers or {}
        self.extensions = extensions or {}

    def problem(self, instance: str | None = None) -> Problem:
        return Problem(
            type=f"urn:firedrop:problem:{self.slug}" if self.slug else "about:blank",
            title=self.title,
            status=self.status,
            detail=self.detail,
            instance=instance,
            errors=self.errors,
        )


def problem_response(error: ServiceError, instance: str | None = None) -> JSONResponse:
    body = error.problem(instance).model_dump(mode="json")
    body["errors"] = [_json_safe_error(e) for e in body["errors"]]
    body.update(error.extensions)
    return JSONResponse(
        body, status_code=error.status, headers=error.headers, media_type=PROBLEM_MEDIA_TYPE
    )


def _json_safe(value: Any) -> Any:
    """Echo a value back only if it is a small JSON scalar; NaN becomes its name."""
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if value is None or isinstance(value, bool | int | float):
        return value
    if isinstance(value, str):
        return value if len(value) <= 200 else value[:200] + "..."
    return None


def _json_safe_error(error: dict) -> dict:
    return {
        **error,
        "value": _json_safe(error.get("value")),
        "limit": _json_safe(error.get("limit")),
    }


# Validation errors, in an operator's words.

_BOUND_WORDS = {"gt": "greater than", "ge": "at least", "lt": "less than", "le": "at most"}


def _message(err: dict) -> tuple[str, Any]:
    kind = err.get("type", "")
    ctx = err.get("ctx") or {}
    for bound, words in _BOUND_WORDS.items():
        if bound in ctx and kind in (
            "greater_than",
            "greater_than_equal",
            "less_than",
            "less_than_equal",
        ):
            return f"must be {words} {ctx[bound]} (got {_json_safe(err.get('input'))})", ctx[bound]
    if kind == "missing":
        return "is required", None
    if kind == "extra_forbidden":
        return "is not a known field; remove it or check its spelling", None
    if kind == "finite_number":
        return "must be a finite number (NaN and infinity are not allowed)", None
    if kind in ("float_parsing", "float_type", "int_parsing", "int_type", "int_from_float"):
        return f"must be a number (got {_json_safe(err.get('input'))!r})", None
    if kind in ("too_short", "too_long"):
        low, high = ctx.get("min_length"), ctx.get("max_length")
        if low == high and low is not None:
            return f"must have exactly {low} items", low
        return err.get("msg", "has the wrong length"), high if kind == "too_long" else low
    if kind == "union_tag_invalid":
        expected = ctx.get("expected_tags", "")
        return (
            f"unknown {ctx.get('discriminator', 'kind')} {ctx.get('tag')!r}; use {expected}",
            None,
        )
    if kind == "union_tag_not_found":
        return f"needs {ctx.get('discriminator', 'a tag')} to say which kind it is", None
    if kind == "literal_error":
        return f"must be one of {ctx.get('expected')}", ctx.get("expected")
    if kind == "json_invalid":
        return f"is not valid JSON: {ctx.get('error', 'parse error')}", None
    if kind == "value_error":
        return str(err.get("msg", "")).removeprefix("Value error, "), None
    return err.get("msg", "is invalid"), None


def _dotted(loc: tuple, body: Any) -> str:
    """Dotted JSON path of a location, without FastAPI's ``body`` and union tags.

    Pydantic puts the tag of a discriminated union into the location
    (``payload.release.pump.flow_kg_per_s``); walking the request body tells
    a tag from a real key, so the path is the one in the operator's JSON.
    """
    parts = list(loc)
    if parts and parts[0] in ("body", "query", "path", "header"):
        parts = parts[1:]
    out: list[str] = []
    node = body
    for part in parts:
        if isinstance(node, dict) and part in node:
            node = node[part]
        elif isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node):
            node = node[part]
        elif isinstance(node, dict) and isinstance(part, str) and part in node.values():
            continue  # A discriminator tag, not a key.
        else:
            node = None
        out.append(str(part))
    return ".".join(out) or "body"


def field_errors(errors: list[dict], body: Any = None) -> list[FieldError]:
    result = []
    for err in errors:
        message, limit = _message(err)
        # A parse error's location is a character offset, not a field.
        where = ("body",) if err.get("type") == "json_invalid" else tuple(err.get("loc", ()))
        result.append(
            FieldError(
                loc=_dotted(where, body),
                message=message,
                value=_json_safe(err.get("input")),
                limit=_json_safe(limit),
            )
        )
    return result


def validation_problem(errors: list[FieldError], detail: str | None = None) -> ServiceError:
    names = ", ".join(dict.fromkeys(e.loc for e in errors))
    return ServiceError(
        422,
        detail or f"{len(errors)} field(s) need attention: {names}",
        slug="invalid-request",
        errors=errors,
    )


def scenario_problem(loc: str, message: str, value: Any = None, limit: Any = None) -> ServiceError:
    """422 for a request that is valid JSON but that the planner's physics refuses."""
    return ServiceError(
        422,
        f"the planner cannot fly this scenario: {loc}: {message}",
        title="Scenario not flyable",
        slug="scenario-rejected",
        errors=[FieldError(loc=loc, message=message, value=value, limit=limit)],
    )


# Handlers.


async def _service_error(request: Request, exc: ServiceError) -> JSONResponse:
    return problem_response(exc, request.url.path)


async def _validation_error(request: Request, exc: RequestValidationError) -> JSONResponse:
    errors = field_errors(list(exc.errors()), getattr(exc, "body", None))
    return problem_response(validation_problem(errors), request.url.path)


async def _http_error(request: Request, exc: StarletteHTTPException) -> JSONResponse:
    if exc.status_code == 404:
        detail = f"there is nothing at {request.method} {request.url.path}; see /docs"
    elif exc.status_code == 405:
        detail = f"{request.method} is not allowed on {request.url.path}; see /docs"
    else:
        detail = str(exc.detail)
    return problem_response(
        ServiceError(exc.status_code, detail, headers=dict(exc.headers or {})), request.url.path
    )


async def _unexpected(request: Request, exc: Exception) -> JSONResponse:
    log.exception("unexpected error on %s %s", request.method, request.url.path)
    return problem_response(
        ServiceError(
            500,
            "the service failed unexpectedly; the error is in its log. Try again, and "
            "report it if it repeats",
            slug="internal",
        ),
        request.url.path,
    )


def install(app: FastAPI) -> None:
    app.add_exception_handler(ServiceError, _service_error)
    app.add_exception_handler(RequestValidationError, _validation_error)
    app.add_exception_handler(StarletteHTTPException, _http_error)
    app.add_exception_handler(Exception, _unexpected)


PROBLEM_RESPONSES: dict[int | str, dict[str, Any]] = {
    status: {
        "model": Problem,
        "description": title,
        "content": {PROBLEM_MEDIA_TYPE: {"schema": {"$ref": "#/components/schemas/Problem"}}},
    }
    for status, title in _TITLES.items()
}


def responses(*statuses: int) -> dict[int | str, dict[str, Any]]:
    """OpenAPI entries for the problem answers a route can give."""
    return {status: PROBLEM_RESPONSES[status] for status in statuses}
