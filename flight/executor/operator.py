"""The operator's abort: SIGINT, SIGTERM, or a key (``a`` then Enter, or Ctrl-C) on the terminal.

The executor asks :meth:`OperatorAbort.reason` every tick; the first signal or
key is an abort (brake and climb, hold, hand back), a second SIGINT is Python's
KeyboardInterrupt as usual.
"""

from __future__ import annotations

import signal
import sys
import threading
from types import FrameType
from typing import Any


class OperatorAbort:
    """The operator's abort request, from signals (main thread only) and the terminal."""

    def __init__(self) -> None:
        self._reason: str | None = None
        self._previous: dict[int, Any] = {}

    def reason(self) -> str | None:
        return self._reason

    def request(self, reason: str) -> None:
        if self._reason is None:
            self._reason = reason

    def install(self, keys: bool = True) -> None:
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._previous[sig] = signal.signal(sig, self._on_signal)
        if keys and sys.stdin is not None and sys.stdin.isatty():
            threading.Thread(target=self._keys, daemon=True).start()

    def uninstall(self) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous = {}

    def _on_signal(self, signum: int, frame: FrameType | None) -> None:
        if signum == signal.SIGINT and self._reason is not None:
            raise KeyboardInterrupt
        self.request(f"operator abort ({signal.Signals(signum).name})")

    def _keys(self) -> None:
        for line in sys.stdin:
            if line.strip().lower().startswith("a"):
                self.request("operator abort (key)")
                return
