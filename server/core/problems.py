"""RFC 9457 problem details: the one shape of every 4xx and 5xx answer.

``ServiceError`` is raised anywhere in the service with a status, a title an
operator understands and a detail saying what to change; ``install`` turns it,
FastAPI's validation errors, Starlette's HTTP errors and any unexpected
exception into ``application/problem+json`` built from ``schemas.Problem``.
No stack trace ever leaves the process: unexpected errors are logged here and
answered with a generic 500. Validation errors are worded by
``schemas.field_errors``, as the planner and the CLI word them.
"""

from __future__ import annotations

import json
import logging
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.routing import compile_path

from schemas import FieldError, Problem, field_errors, json_safe

log = logging.getLogger("firedrop.server")

PROBLEM_MEDIA_TYPE = "application/problem+json"

_TITLES = {
    400: "Bad request",
    401: "API key required",
    403: "Forbidden",
    404: "Not found",
    405: "Method not allowed",
    406: "Not acceptable",
    408: "Request timeout",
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


class ProblemResponse(JSONResponse):
    """JSON in ASCII: whatever text a refusal echoes (a lone surrogate from a client's
    string, say) renders as escapes instead of failing to encode."""

    media_type = PROBLEM_MEDIA_TYPE

    def render(self, content: Any) -> bytes:
        return json.dumps(content, ensure_ascii=True, allow_nan=False).encode("ascii")


def problem_response(error: ServiceError, instance: str | None = None) -> JSONResponse:
    body = error.problem(instance).model_dump(mode="json")
    body["errors"] = [_json_safe_error(e) for e in body["errors"]]
    body.update(error.extensions)
    return ProblemResponse(body, status_code=error.status, headers=error.headers)


def _json_safe_error(error: dict) -> dict:
    return {
        **error,
        "value": json_safe(error.get("value")),
        "limit": json_safe(error.get("limit")),
    }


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
        allowed = _allowed_methods(request)
        detail = (
            f"{request.method} is not allowed on {request.url.path}; "
            f"use {', '.join(allowed) or 'another path'} (see /docs)"
        )
        if allowed:
            exc.headers = {**(exc.headers or {}), "Allow": ", ".join(allowed)}
    else:
        detail = str(exc.detail)
    return problem_response(
        ServiceError(exc.status_code, detail, headers=dict(exc.headers or {})), request.url.path
    )


def _allowed_methods(request: Request) -> list[str]:
    """Every method the OpenAPI document gives this path (Starlette names one route's only)."""
    app = request.app
    table = getattr(app.state, "allowed_methods", None)
    if table is None:
        table = [
            (compile_path(path)[0], sorted(m.upper() for m in operations))
            for path, operations in app.openapi().get("paths", {}).items()
        ]
        app.state.allowed_methods = table
    methods = {m for pattern, ms in table if pattern.match(request.url.path) for m in ms}
    return sorted(methods)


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
    # Starlette types every handler as taking Exception; each of these takes its own class.
    app.add_exception_handler(ServiceError, _service_error)  # type: ignore[arg-type]
    app.add_exception_handler(RequestValidationError, _validation_error)  # type: ignore[arg-type]
    app.add_exception_handler(StarletteHTTPException, _http_error)  # type: ignore[arg-type]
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
