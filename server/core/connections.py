"""How many connections this process serves, from its descriptor limit, and what the rest get.

Every connection holds a file descriptor, and so do the store, the workers' pipes, a
worker being replaced and an export; a process out of descriptors cannot accept,
open its store or start a worker. So the cap on connections is derived from
``RLIMIT_NOFILE``: what the limit leaves after the descriptors open once the service
has started, a spare for its own files and one accept burst (the listen backlog),
and at most ``FIREDROP_MAX_CONNECTIONS``.

Past the cap a few more connections (:data:`HEALTH_CONNECTIONS`) are served the
health endpoints only, so a probe is answered while clients hold every other one;
anything else they ask is a 503 problem with ``Retry-After``. One more connection
closes the oldest idle one (no request in flight) to make room, or, with none idle,
is closed at once. Warnings about it, about malformed requests and about failed
accepts are rate-limited (:class:`RateLimitedWarning`): a flood makes one line per
:data:`WARN_EVERY_S`, not one per connection.
"""

from __future__ import annotations

import logging
import os
import resource
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from starlette.types import ASGIApp, Receive, Scope, Send

from server.core.problems import ServiceError, problem_response

log = logging.getLogger("firedrop.server")

HEALTH_PATHS = frozenset({"/healthz", "/readyz", "/metrics"})
"""Answered on every connection, over the cap too."""
HEALTH_CONNECTIONS = 8
"""Connections past the cap that are served the health endpoints only."""
FD_SPARE = 32
"""Descriptors kept free beyond those open at start: a replacement worker's pipes and
sentinel, the store's journal, a log file, an export's temporary buffers."""
FDS_PER_WORKER = 4
"""A worker's descriptors in the service process (its pipe, sentinel, spare), counted
when the workers are still starting as the cap is set."""
MAX_BACKLOG = 2048
"""uvicorn's default listen backlog; a lower descriptor limit gets a shorter one."""
WARN_EVERY_S = 10.0
"""At most one warning of a kind this often; the next says how many were not logged."""
OVERFLOW_KEY = "firedrop.overflow"
"""Scope key set on a request that arrived on a connection past the cap."""


def backlog_for(soft_limit: int) -> int:
    """The listen backlog: one accept burst takes this many descriptors at once."""
    return max(16, min(MAX_BACKLOG, soft_limit // 8))


def descriptor_limit() -> int:
    """The soft ``RLIMIT_NOFILE`` of this process (a large number if unlimited)."""
    soft, _ = resource.getrlimit(resource.RLIMIT_NOFILE)
    return 1 << 20 if soft == resource.RLIM_INFINITY else int(soft)


def descriptors_open() -> int:
    """Descriptors this process has open now (Linux), or a guess of 64 elsewhere."""
    try:
        return len(os.listdir("/proc/self/fd"))
    except OSError:
        return 64


@dataclass(frozen=True)
class ConnectionLimits:
    """``serve`` connections served in full, ``health`` more served the probes only."""

    serve: int
    health: int
    descriptors: int
    """The soft descriptor limit they were derived from."""

    @property
    def total(self) -> int:
        return self.serve + self.health


def connection_limits(setting: int, soft_limit: int, in_use: int) -> ConnectionLimits:
    """The cap of ``setting`` (``FIREDROP_MAX_CONNECTIONS``) within ``soft_limit``
    descriptors of which ``in_use`` are taken by the service itself."""
    room = soft_limit - in_use - FD_SPARE - backlog_for(soft_limit) - HEALTH_CONNECTIONS
    return ConnectionLimits(max(1, min(setting, room)), HEALTH_CONNECTIONS, soft_limit)


class RateLimitedWarning:
    """A warning logged at most once per ``every_s``, with the count of those held back."""

    def __init__(self, logger: logging.Logger, every_s: float = WARN_EVERY_S) -> None:
        self._log = logger
        self._every_s = every_s
        self._last: dict[str, float] = {}
        self._held: dict[str, int] = {}

    def warn(self, kind: str, message: str, *args: Any) -> None:
        now = time.monotonic()
        if now - self._last.get(kind, -self._every_s) < self._every_s:
            self._held[kind] = self._held.get(kind, 0) + 1
            return
        held = self._held.pop(kind, 0)
        self._last[kind] = now
        suffix = f" ({held} more like it in the last {self._every_s:g} s)" if held else ""
        self._log.warning(message + suffix, *args)


class FloodFilter(logging.Filter):
    """Rate-limit uvicorn's per-connection warnings ("Invalid HTTP request received.")."""

    def __init__(self, warnings: RateLimitedWarning) -> None:
        super().__init__()
        self._warnings = warnings

    def filter(self, record: logging.LogRecord) -> bool:
        if record.levelno != logging.WARNING:
            return True
        self._warnings.warn(f"uvicorn:{record.msg}", "%s", record.getMessage())
        return False


def quiet_accept_errors(warnings: RateLimitedWarning) -> Any:
    """An event-loop exception handler that logs a failed ``accept()`` (out of descriptors)
    as a rate-limited warning without its traceback; everything else as asyncio would."""

    def handle(loop: Any, context: Mapping[str, Any]) -> None:
        message = str(context.get("message", ""))
        if "accept()" in message:
            warnings.warn(
                "accept",
                "cannot accept connections: %s (%s); the descriptor limit (ulimit -n) is "
                "too low for the connections open",
                message,
                context.get("exception"),
            )
            return
        loop.default_exception_handler(context)

    return handle


class ConnectionOverflow:
    """ASGI middleware: a request on a connection past the cap gets the health endpoints,
    or a 503 problem with ``Retry-After`` (closing its connection)."""

    def __init__(self, app: ASGIApp, warnings: RateLimitedWarning) -> None:
        self.app = app
        self.warnings = warnings

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if (
            scope["type"] != "http"
            or not scope.get(OVERFLOW_KEY)
            or scope.get("path") in HEALTH_PATHS
        ):
            await self.app(scope, receive, send)
            return
        limits: ConnectionLimits = scope[OVERFLOW_KEY]
        self.warnings.warn(
            "overflow",
            "more than %d connections open (FIREDROP_MAX_CONNECTIONS within ulimit -n %d): "
            "requests on the others are answered 503",
            limits.serve,
            limits.descriptors,
        )
        error = ServiceError(
            503,
            f"this service has {limits.serve} connections open, its limit "
            f"(FIREDROP_MAX_CONNECTIONS, within its descriptor limit of {limits.descriptors}); "
            "try again in a moment, reusing one connection for many requests",
            title="Too many connections",
            slug="too-many-connections",
            headers={"Retry-After": "1", "Connection": "close"},
        )
        await problem_response(error, scope.get("path"))(scope, receive, send)
