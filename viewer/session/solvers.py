"""How far the service's compiled solvers are, for the status: ``solvers: 7 of 19 compiled``.

A service started on an empty solver cache compiles its solver libraries in the
background, the default request's first (docs/service.md, "Compiled solvers"); until a
plan's libraries land it solves on CasADi's VM, slower. :class:`SolverWatch` asks
``GET /readyz`` (its ``solvers`` member) every few seconds while that lasts and hands
the line to the status; a service that does not say is not asked again.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from typing import Any

import schemas

log = logging.getLogger(__name__)

POLL_S = 2.0
"""How often the compile's progress is asked while it lasts."""


def solvers_text(progress: schemas.SolverProgress | None) -> str:
    """The status line of the compile, or "" when there is nothing to wait for."""
    if progress is None or progress.state in ("off", "cached", "checking"):
        return ""
    counts = f"solvers: {progress.compiled} of {progress.total} compiled"
    if progress.state == "done":
        return f"{counts}: every plan runs on the compiled solvers"
    if progress.state == "failed":
        return f"{counts}; the compile failed, plans run on CasADi's VM (slower): {progress.detail}"
    first = (
        "the default request's are in"
        if progress.first_compiled >= progress.first_total
        else f"the default request's first: {progress.first_compiled} of {progress.first_total}"
    )
    return f"{counts} ({first}); plans of the rest run on CasADi's VM meanwhile, slower"


class SolverWatch:
    """Polls ``service.readyz()`` on a daemon thread until the compile ends; calls
    ``on_text(line)`` whenever the line changes."""

    def __init__(self, service: Any, on_text: Callable[[str], None]) -> None:
        self._service = service
        self._on_text = on_text
        self._stop = threading.Event()
        self.text = ""
        self._thread = threading.Thread(target=self._loop, name="firedrop-solvers", daemon=True)
        if callable(getattr(service, "readyz", None)):
            self._thread.start()

    def check(self) -> bool:
        """Ask once; True while the compile goes on."""
        try:
            readiness = self._service.readyz()
        except Exception as exc:  # An unreachable service says so in the status already.
            log.debug("no solver progress: %s", exc)
            return True
        progress = getattr(readiness, "solvers", None)
        text = solvers_text(progress)
        if text != self.text:
            self.text = text
            self._on_text(text)
        return progress is not None and progress.state in ("checking", "compiling")

    def _loop(self) -> None:
        while not self._stop.is_set():
            if not self.check():
                return
            self._stop.wait(POLL_S)

    def close(self) -> None:
        self._stop.set()
