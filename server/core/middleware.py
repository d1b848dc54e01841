"""Small ASGI middlewares: allowed hosts, a cap and a clock on request bodies, request metrics.

All are plain ASGI (no BaseHTTPMiddleware) so they add no task per request
and see the body before FastAPI parses it.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from starlette.types import ASGIApp, Message, Receive, Scope, Send

from server.core.metrics import Metrics
from server.core.problems import ServiceError, problem_response

_WITH_BODY = {"POST", "PUT", "PATCH"}
KNOWN_METHODS = frozenset({"GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS"})
"""Methods counted by name in the metrics; any other is counted as "other"."""


@dataclass(frozen=True)
class BodyCap:
    """How large a body may be and how long it may take, and the words of each refusal."""

    max_bytes: int
    timeout_s: float
    bytes_setting: str = "FIREDROP_MAX_BODY_BYTES"
    timeout_setting: str = "FIREDROP_BODY_TIMEOUT_S"
    too_large: str = "A plan request is a few kB: check what is being sent"
    too_slow: str = "send it at once, a plan request is a few kB"


class BodyLimit:
    """Refuse bodies above ``max_bytes`` with 413, whether or not they say their length.

    Bodies are small (a plan request is a few kB), so reading the whole body
    here and replaying it to the app costs nothing and closes chunked uploads
    that would otherwise stream without bound. A path in ``caps`` (a DEM upload)
    has its own :class:`BodyCap`, checked the same way before the body is read whole.
    """

    def __init__(
        self,
        app: ASGIApp,
        max_bytes: int,
        timeout_s: float = 15.0,
        caps: Mapping[str, BodyCap] | None = None,
    ):
        self.app = app
        self.max_bytes = max_bytes
        self.timeout_s = timeout_s
        self.caps = dict(caps or {})

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or scope["method"] not in _WITH_BODY:
            await self.app(scope, receive, send)
            return
        path = str(scope.get("path", "")).rstrip("/")
        cap = self.caps.get(path) or BodyCap(self.max_bytes, self.timeout_s)
        declared = dict(scope["headers"]).get(b"content-length")
        if declared is not None and declared.isdigit() and int(declared) > cap.max_bytes:
            await self._refuse(scope, receive, send, int(declared), cap)
            return
        try:
            async with asyncio.timeout(cap.timeout_s):
                body = await self._read(receive, cap.max_bytes)
        except TimeoutError:
            error = ServiceError(
                408,
                f"the request body did not arrive within {cap.timeout_s:g} s "
                f"({cap.timeout_setting}); {cap.too_slow}",
                title="Request timeout",
                slug="body-timeout",
                headers={"Connection": "close"},
            )
            await problem_response(error, scope.get("path"))(scope, receive, send)
            return
        if body is None:
            return  # The client went away before sending it all: nobody to answer.
        if len(body) > cap.max_bytes:
            await self._refuse(scope, receive, send, len(body), cap)
            return
        replayed = False

        async def replay() -> Message:
            nonlocal replayed
            if not replayed:
                replayed = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        await self.app(scope, replay, send)

    async def _read(self, receive: Receive, max_bytes: int) -> bytes | None:
        """The whole body; None if the client left; more than ``max_bytes`` stops early."""
        chunks, size = [], 0
        while True:
            message = await receive()
            if message["type"] != "http.request":
                return None
            chunk = message.get("body", b"")
            size += len(chunk)
            chunks.append(chunk)
            if size > max_bytes or not message.get("more_body", False):
                return b"".join(chunks)

    async def _refuse(
        self, scope: Scope, receive: Receive, send: Send, size: int, cap: BodyCap
    ) -> None:
        error = ServiceError(
            413,
            f"the request body has {size} bytes or more; this service takes at most "
            f"{cap.max_bytes} ({cap.bytes_setting}). {cap.too_large}",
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
            method = scope["method"] if scope["method"] in KNOWN_METHODS else "other"
            self.metrics.requests.labels(method, route, str(status[0])).inc()
            self.metrics.request_seconds.labels(method, route).observe(
                time.perf_counter() - started
            )


def _route_template(scope: Scope) -> str:
    # The template (/v1/plans/{plan_id}), not the path: plan ids would explode the labels.
    route: Any = scope.get("route")
    return getattr(route, "path", None) or "unmatched"


class AllowedHosts:
    """Answer only requests whose Host header names this service (400 otherwise).

    Without it a web page on any domain could reach the key-less loopback demo
    through DNS rebinding: its name resolves to 127.0.0.1, the browser sends
    ``Host: that.domain``, and this check refuses it.
    """

    def __init__(self, app: ASGIApp, hosts: list[str]):
        self.app = app
        self.hosts = {host.lower() for host in hosts}

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        given = dict(scope["headers"]).get(b"host", b"").decode("latin-1")
        if _host_name(given) in self.hosts:
            await self.app(scope, receive, send)
            return
        error = ServiceError(
            400,
            f"this service does not answer for the host {given[:100]!r}; call it by one of "
            f"{', '.join(sorted(self.hosts))} or add the name to FIREDROP_ALLOWED_HOSTS",
            title="Host not allowed",
            slug="host-not-allowed",
        )
        await problem_response(error, scope.get("path"))(scope, receive, send)


def _host_name(host: str) -> str:
    """The name of a Host header value, without its port (``[::1]:8000`` -> ``[::1]``)."""
    host = host.strip().lower()
    if host.startswith("["):
        return host[: host.find("]") + 1]
    return host.rsplit(":", 1)[0] if host.count(":") == 1 else host
