"""uvicorn's h11 protocol, held to this service's bounds: a clock on headers, their size,
request smuggling refused, and connections within :mod:`server.core.connections`' cap.

- uvicorn closes an idle keep-alive connection after ``timeout_keep_alive`` but starts
  no clock on a fresh connection, nor on one that sends half a request line and stops;
  each would hold a descriptor for ever. A connection that has not sent complete
  request headers ``header_timeout_s`` after it opened or after its last response is
  closed.
- h11 takes a request with both ``Content-Length`` and ``Transfer-Encoding`` (it reads
  the body chunked, and waits for chunks the client never meant to send); RFC 9112
  section 6.3 calls that a smuggling attempt to be refused: 400, connection closed.
- h11 refuses headers over its limit only while they arrive in pieces; a whole
  request's headers over ``max_header_bytes`` are refused too: 431.
- Both, and anything else h11 refuses, are answered as problem+json (uvicorn's own
  answer is a text/plain 400 whatever the problem).
"""

from __future__ import annotations

import asyncio
import json
import time
from typing import Any

import h11
from uvicorn.protocols.http.h11_impl import H11Protocol

from server.core.connections import OVERFLOW_KEY, ConnectionLimits, RateLimitedWarning

_TITLES = {400: "Bad request", 431: "Request header fields too large"}


class CheckedConnection(h11.Connection):
    """h11's server side, also refusing what h11 lets through (see the module)."""

    max_header_bytes = 16 * 1024
    refusal: tuple[int, str] | None = None
    """(status, detail) of the last refusal, for the answer."""

    def next_event(self) -> Any:
        try:
            event = super().next_event()
        except h11.RemoteProtocolError as exc:
            if self.refusal is None:
                self.refusal = _refusal_of(exc, self.max_header_bytes)
            raise
        if isinstance(event, h11.Request):
            self._check(event)
        return event

    def _check(self, event: h11.Request) -> None:
        names = {name.lower() for name, _ in event.headers}
        if b"content-length" in names and b"transfer-encoding" in names:
            self._refuse(
                400,
                "the request has both Content-Length and Transfer-Encoding, which RFC 9112 "
                "(section 6.3) refuses: send one of them",
            )
        size = (
            len(event.method)
            + len(event.target)
            + sum(len(name) + len(value) + 4 for name, value in event.headers)
        )
        if size > self.max_header_bytes:
            self._refuse(
                431,
                f"the request line and headers have {size} bytes; this service takes at most "
                f"{self.max_header_bytes} (FIREDROP_MAX_HEADER_BYTES): send fewer or shorter "
                "headers",
            )

    def _refuse(self, status: int, detail: str) -> None:
        self.refusal = (status, detail)
        raise h11.RemoteProtocolError(detail, error_status_hint=status)


def _refusal_of(exc: h11.RemoteProtocolError, max_header_bytes: int) -> tuple[int, str]:
    status = exc.error_status_hint
    if status == 431:
        detail = (
            f"the request headers are longer than {max_header_bytes} bytes "
            "(FIREDROP_MAX_HEADER_BYTES): send fewer or shorter headers"
        )
    else:
        status, detail = 400, f"the request is not valid HTTP/1.1 ({exc}); check the client"
    return status, detail


def problem_bytes(status: int, detail: str, slug: str) -> bytes:
    """An RFC 9457 problem as JSON, for answers written below the ASGI app."""
    body = {
        "type": f"urn:firedrop:problem:{slug}",
        "title": _TITLES.get(status, "Bad request"),
        "status": status,
        "detail": detail,
        "errors": [],
    }
    return json.dumps(body, ensure_ascii=True).encode("ascii")


class HeaderTimeoutH11Protocol(H11Protocol):
    """``H11Protocol`` with this service's bounds (see the module). The subclass made by
    :func:`protocol_with` carries the settings and the open connections, oldest first."""

    header_timeout_s = 10.0
    max_header_bytes = 16 * 1024
    bounds: Connections
    _header_timer: asyncio.TimerHandle | None = None

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.conn = CheckedConnection(h11.SERVER, self.max_header_bytes)
        self.conn.max_header_bytes = self.max_header_bytes

    def connection_made(self, transport: asyncio.Transport) -> None:  # type: ignore[override]
        super().connection_made(transport)
        self.bounds.opened[self] = time.monotonic()
        self._arm_header_timer()
        self._admit()

    def on_response_complete(self) -> None:
        super().on_response_complete()
        self._arm_header_timer()

    def connection_lost(self, exc: Exception | None) -> None:
        self.bounds.opened.pop(self, None)
        if self._header_timer is not None:
            self._header_timer.cancel()
        super().connection_lost(exc)

    def send_400_response(self, msg: str) -> None:
        refusal = getattr(self.conn, "refusal", None)
        status, detail = refusal or (400, "the request is not valid HTTP/1.1")
        slug = "header-too-large" if status == 431 else "bad-http-request"
        body = problem_bytes(status, detail, slug)
        headers = [
            (b"content-type", b"application/problem+json"),
            (b"content-length", str(len(body)).encode()),
            (b"connection", b"close"),
        ]
        reason = _TITLES.get(status, "Bad request").encode()
        for event in (
            h11.Response(status_code=status, headers=headers, reason=reason),
            h11.Data(data=body),
            h11.EndOfMessage(),
        ):
            self.transport.write(self.conn.send(event))
        self.transport.close()

    def _admit(self) -> None:
        """Over the cap: the health endpoints only; over that, make room or close."""
        limits, opened = self.bounds.limits, self.bounds.opened
        if limits is None or len(opened) <= limits.serve:
            return
        if len(opened) > limits.total and not self._evict_idle():
            self.bounds.warnings.warn(
                "refused",
                "%d connections open, the most this service keeps (FIREDROP_MAX_CONNECTIONS "
                "within ulimit -n %d): new ones are closed",
                len(opened) - 1,
                limits.descriptors,
            )
            self.transport.close()
            return
        app = self.app

        async def overflow(scope: Any, receive: Any, send: Any) -> None:
            scope[OVERFLOW_KEY] = limits
            await app(scope, receive, send)

        self.app = overflow

    def _evict_idle(self) -> bool:
        """Close the oldest connection with no request in flight; False if there is none."""
        opened = self.bounds.opened
        for other in opened:
            if other is self or other.transport is None or other.transport.is_closing():
                continue
            if other.cycle is None or other.cycle.response_complete:
                other.transport.close()
                opened.pop(other, None)
                return True
        return False

    def _arm_header_timer(self) -> None:
        if self._header_timer is not None:
            self._header_timer.cancel()
        self._header_timer = self.loop.call_later(self.header_timeout_s, self._headers_overdue)

    def _headers_overdue(self) -> None:
        # Still IDLE: no complete request line and headers since the clock started.
        if self.conn.their_state is h11.IDLE and not self.transport.is_closing():
            self.transport.close()


class Connections:
    """The open connections of one server and their limits (set once the service started)."""

    def __init__(self, setting: int, warnings: RateLimitedWarning) -> None:
        self.setting = setting
        self.warnings = warnings
        self.opened: dict[HeaderTimeoutH11Protocol, float] = {}
        self.limits: ConnectionLimits | None = None


def protocol_with(
    header_timeout_s: float, max_header_bytes: int, connections: Connections
) -> type[HeaderTimeoutH11Protocol]:
    """The protocol class for uvicorn's ``http=``: these bounds, these connections."""

    return type(
        "HeaderTimeoutH11Protocol",
        (HeaderTimeoutH11Protocol,),
        {
            "header_timeout_s": header_timeout_s,
            "max_header_bytes": max_header_bytes,
            "bounds": connections,
        },
    )
