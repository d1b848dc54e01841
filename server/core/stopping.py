"""uvicorn's server, giving the work back as soon as a graceful stop begins.

uvicorn stops in this order: close the listeners, wait up to
``timeout_graceful_shutdown`` for open requests to end, cancel the rest (their clients
got a text/plain 500 and the log a traceback), then run the app's lifespan shutdown.
The service's requests that wait for a plan end only when the plan is stored, so
they ran into that timeout while the pool, stopped only by the lifespan, went on
solving; the plans were then stored under ids the clients never learnt. Here the
listeners close and the service's work is given back (``on_stop``: queued and
running jobs back to the store, each waiting client answered 503 with its job's
Location) before uvicorn waits, so the wait is short and bounded.
"""

from __future__ import annotations

import asyncio
import logging
import socket
from collections.abc import Awaitable, Callable

import uvicorn

log = logging.getLogger("firedrop.server")

GIVE_BACK_S = 10.0
"""The most a stop waits for the work to be given back before uvicorn's own stop."""


class StoppingServer(uvicorn.Server):
    """``uvicorn.Server`` that runs ``on_stop`` first when it shuts down (see the module)."""

    def __init__(self, config: uvicorn.Config, on_stop: Callable[[], Awaitable[None]]) -> None:
        super().__init__(config)
        self._on_stop = on_stop

    async def shutdown(self, sockets: list[socket.socket] | None = None) -> None:
        for server in self.servers:
            server.close()  # No new connections while the work is given back.
        log.info("stopping: taking no new work, giving the queued and running jobs back")
        try:
            async with asyncio.timeout(GIVE_BACK_S):
                await self._on_stop()
        except TimeoutError:
            log.error("stopping: the jobs were not all given back within %g s", GIVE_BACK_S)
        await super().shutdown(sockets)
