"""A worker's heartbeat as its slot hears it: when it was last heard, and what silence means.

Every worker says it is alive every ``server.pool.worker.HEARTBEAT_S`` (0.5 s) from a
thread of its own, solving or not; a plan's solves let that thread run (its longest
pause is a fraction of a second, `python -m bench.service.bench_heartbeat`). So a silence
means the process stopped answering: stopped (SIGSTOP), hung with the interpreter
held, or deadlocked whole.

- Silent for :data:`STALE_S`: ``/readyz`` reports the worker ``stalled`` and it takes
  no new task.
- Silent for :data:`TIMEOUT_S`, or at its task's deadline after :data:`STALE_S` of
  silence: killed and replaced, and its task handed to the next worker, once
  (:data:`RETRIES`); a second silence fails it (``WorkerStalled``, 503).

A worker that goes on beating but does not answer (its main thread stuck alone)
is the deadline's: killed at ``deadline_s`` plus the grace, the plan a 504.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from multiprocessing.connection import Connection

STALE_S = 2.0
"""Silence after which a worker is reported stalled and given no new task."""
TIMEOUT_S = 10.0
"""Silence after which a worker is killed and replaced."""
RETRIES = 1
"""Times a task whose worker stopped answering is handed to another worker."""


@dataclass
class Heartbeat:
    """When a worker was last heard (any message counts)."""

    last: float = field(default_factory=time.monotonic)

    def heard(self) -> None:
        self.last = time.monotonic()

    def silence_s(self) -> float:
        return time.monotonic() - self.last

    def stale(self) -> bool:
        return self.silence_s() > STALE_S

    def stopped(self) -> bool:
        return self.silence_s() > TIMEOUT_S

    def timeout_at(self) -> float:
        """The monotonic time at which the worker counts as stopped if it stays silent."""
        return self.last + TIMEOUT_S


def hear(conn: Connection, heartbeat: Heartbeat) -> bool:
    """Read what an idle worker sent (heartbeats) without waiting; False if its pipe broke.

    A heartbeat is one write of a few dozen bytes, so a message that is there is there
    whole: reading it never blocks on a worker stopped halfway through.
    """
    try:
        while conn.poll(0):
            conn.recv()
            heartbeat.heard()
    except (EOFError, OSError):
        return False
    return True


def silence_words(heartbeat: Heartbeat) -> str:
    return f"no heartbeat for {heartbeat.silence_s():.0f} s"
