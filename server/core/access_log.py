"""One access line per request, with what the answer was about (replaces uvicorn's).

A plan's line carries its id, status and solve time; a 202 the job's id and
state; every 4xx and 5xx the reason the problem gave (its first refused field,
or its detail). The middleware only watches: it forwards every message as it
comes and reads a copy of JSON bodies up to ``MAX_PEEK_BYTES``.
"""

from __future__ import annotations

import json
import logging
import time
from typing import Any

from starlette.types import ASGIApp, Message, Receive, Scope, Send

from server.core.connections import OVERFLOW_KEY

log = logging.getLogger("firedrop.access")

MAX_PEEK_BYTES = 4_000_000
"""Largest body read for its fields: a default plan is about 170 kB, exports are skipped."""
QUIET_PATHS = ("/healthz", "/readyz", "/metrics")
"""Probes: logged at debug level, or a health check polling them would fill the log."""


def answer_fields(status: int, content_type: str, body: bytes) -> dict[str, Any]:
    """The fields of an answer worth a log line: plan id, status, solve time; or the reason."""
    if not body or "json" not in content_type:
        return {}
    try:
        data = json.loads(body)
    except ValueError:
        return {}
    if not isinstance(data, dict):
        return {}
    if status >= 400:
        errors = data.get("errors") or []
        if errors and isinstance(errors[0], dict):
            return {"reason": f"{errors[0].get('loc')}: {errors[0].get('message')}"}
        return {"reason": data.get("detail") or data.get("title")}
    if "request" in data and "status" in data:  # a Plan
        timings = data.get("timings") or {}
        solver = data.get("solver") or {}
        return {
            "plan_id": data.get("id"),
            "plan_status": data["status"],
            "solve_ms": timings.get("solve_ms", solver.get("wall_ms")),
        }
    if "state" in data and "location" in data:  # a PlanJob
        return {"plan_id": data.get("id"), "job_state": data["state"]}
    return {}


class AccessLog:
    """ASGI middleware: ``firedrop.access`` logs method, path, status, time and the fields."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        started = time.perf_counter()
        answer: dict[str, Any] = {"status": 500, "type": "", "body": bytearray(), "peek": False}

        async def watch(message: Message) -> None:
            if message["type"] == "http.response.start":
                answer["status"] = message["status"]
                headers = {k.lower(): v for k, v in message.get("headers", [])}
                answer["type"] = headers.get(b"content-type", b"").decode("latin-1")
                answer["peek"] = "json" in answer["type"]
            elif message["type"] == "http.response.body" and answer["peek"]:
                chunk = message.get("body", b"")
                if len(answer["body"]) + len(chunk) > MAX_PEEK_BYTES:
                    answer["peek"], answer["body"] = False, bytearray()
                else:
                    answer["body"].extend(chunk)
            await send(message)

        try:
            await self.app(scope, receive, watch)
        finally:
            self._log(scope, answer, (time.perf_counter() - started) * 1e3)

    @staticmethod
    def _log(scope: Scope, answer: dict[str, Any], elapsed_ms: float) -> None:
        path = scope.get("path", "")
        query = scope.get("query_string", b"").decode("latin-1")
        status = answer["status"]
        if path in QUIET_PATHS or scope.get(OVERFLOW_KEY):
            # Past the connection cap: ConnectionOverflow warns, rate-limited.
            level = logging.DEBUG  # a 503 /readyz while the solvers build is no news either
        else:
            level = logging.INFO if status < 400 else logging.WARNING
        if not log.isEnabledFor(level):
            return
        fields = {
            "method": scope.get("method"),
            "path": f"{path}?{query}" if query else path,
            "status": status,
            "ms": elapsed_ms,
            **answer_fields(status, answer["type"], bytes(answer["body"])),
        }
        log.log(level, "%s %s %d", scope.get("method"), path, status, extra={"fields": fields})
