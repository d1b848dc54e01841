"""Watching the Ray head from the service: whether its GCS still takes connections.

Ray's driver (the service) outlives its head for a minute and then ends itself
("Failed to connect to GCS within 60 seconds ... The program will terminate"). The
pool checks the head's GCS port every :data:`HEAD_CHECK_S` and, after
:data:`LOST_AFTER` refused connections in a row, calls back once, in time to say so
and to rejoin (``server.pool.ray_pool``) before Ray ends the process.
"""

from __future__ import annotations

import socket
import threading
from collections.abc import Callable
from typing import Any

HEAD_CHECK_S = 1.0
LOST_AFTER = 2
"""Refused connections in a row that mean the head is gone (one may be a busy accept)."""


def gcs_address(ray: Any) -> str | None:
    """``host:port`` of the GCS this process is joined to, or None if Ray does not say."""
    try:
        return str(ray.get_runtime_context().gcs_address)
    except Exception:  # noqa: BLE001 - any Ray without the field: no watch, as before
        return None


def reachable(address: str, timeout_s: float = 1.0) -> bool:
    """Whether ``host:port`` takes a TCP connection."""
    host, _, port = address.rpartition(":")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout_s):
            return True
    except (OSError, ValueError):
        return False


class HeadWatch:
    """A daemon thread that checks the head at ``address_of()`` and calls ``on_lost(address)``
    when it stops taking connections, in this thread, then watches again (the head the
    callback joined). It runs until ``stopping`` is set: a local Ray started by the
    callback lives only as long as the thread that started it (Ray ties its processes to
    their parent thread), so this thread must outlive what it starts."""

    def __init__(
        self,
        address_of: Callable[[], str | None],
        on_lost: Callable[[str], None],
        stopping: threading.Event,
    ) -> None:
        self._address_of = address_of
        self._on_lost = on_lost
        self._stopping = stopping
        self._thread = threading.Thread(target=self._run, name="firedrop-ray-head", daemon=True)

    def start(self) -> HeadWatch:
        self._thread.start()
        return self

    def _run(self) -> None:
        misses = 0
        while not self._stopping.wait(HEAD_CHECK_S):
            address = self._address_of()
            if address is None:
                continue
            misses = 0 if reachable(address) else misses + 1
            if misses >= LOST_AFTER:
                misses = 0
                self._on_lost(address)
