"""Two small ASGI middlewares: a cap on request bodies, and request metrics.

Both are plain ASGI (no BaseHTTPMiddleware) so they add no task per request
and see the body before FastAPI parses it.
"""

from __future__ import annotations

import time
from typing import Any

from starlette.types import ASGIApp, Message, Receive, Scope, Send

from server.core.metrics import Metrics
from server.core.problems import ServiceError, problem_response

_WITH_BODY = {"POST", "PUT", "PATCH"}


class BodyLimit:
    """Refuse bodies above ``max_bytes`` with 413, whether or not they say their length.

    Bodies are small (a plan request is a few kB), so reading the whole body
    here and replaying it to the app costs nothing and closes chunked uploads
    that would otherwise stream without bound.
    """

    def __init__(self, app: ASGIApp, max_bytes: int):
        self.app = app
        self.max_bytes = max_bytes

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or scope["method"] not in _WITH_BODY:
            await self.app(scope, receive, send)
            return
        declared = dict(scope["headers"]).get(b"content-length")
        if declared is not None and declared.isdigit() and int(declared) > self.max_bytes:
            await self._refuse(scope, receive, send, int(declared))
            return
        chunks, size = [], 0
        while True:
            message = await receive()
            if message["type"] != "http.request":
                return  # The client went away before sending it all: nobody to answer.
            chunk = message.get("body", b"")
            size += len(chunk)
            if size > self.max_bytes:
                await self._refuse(scope, receive, send, size)
                return
            chunks.append(chunk)
            if not message.get("more_body", False):
                break
        body = b"".join(chunks)
        replayed = False

        async def replay() -> Message:
            nonlocal replayed
            if not replayed:
                replayed = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        await self.app(scope, replay, send)

    async def _refuse(self, scope: Scope, receive: Receive, send: Send, size: int) -> None:
        error = ServiceError(
            413,
            f"the request body has {size} bytes or more; this service takes at most "
            f"{self.max_bytes} (FIREDROP_MAX_BODY_BYTES). A plan request is a few kB: "
            "check what is being sent",
            slug="body-too-large",
        )
        await problem_response(error, scope.get("path"))(scope, receive, send)


class RequestMetrics:
    """Count and time every HTTP request by method, route template and status."""

    def __init__(self, app: ASGIApp, metrics: Metrics):
        self.app = app
        self.metrics = metrics

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        started = time.perf_counter()
        status = [500]

        async def send_and_note(message: Message) -> None:
            if message["type"] == "http.response.start":
                status[0] = message["status"]
            await send(message)

        try:
            await self.app(scope, receive, send_and_note)
        finally:
            route = _route_template(scope)
            method = scope["method"]
            self.metrics.requests.labels(method, route, str(status[0])).inc()
            self.metrics.request_seconds.labels(method, route).observe(
                time.perf_counter() - started
            )


def _route_template(scope: Scope) -> str:
    # The template (/v1/plans/{plan_id}), not the path: plan ids would explode the labels.
    route: Any = scope.get("route")
    return getattr(route, "path", None) or "unmatched"
