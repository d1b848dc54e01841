"""What runs on the Ray cluster for ``RayPool``: a warm solver actor and the board of builds.

Both are plain classes; the pool makes them Ray actors (``ray.remote(...)``), so this
module imports neither Ray nor FastAPI and a worker node needs only the planner.
A ``SolverActor`` is what a process worker is (``server.pool.worker``): it builds a
``Planner`` once and runs the same ``run_task`` per request.
"""

from __future__ import annotations

import os
import socket
import time
from collections.abc import Mapping
from typing import Any

from server.pool.base import TerrainFile
from server.pool.worker import run_task, start_planner


class BuildBoard:
    """The builds each running task announced, read by the pool when the task's kill time comes.

    A process worker announces a build over its pipe while it solves; a Ray actor
    method cannot answer before it returns, and CasADi holds the actor's GIL through
    a solve, so a query to the actor itself would wait for the very solve it asks about.
    The actor's fire-and-forget calls here are how the pool hears of a build in time.
    """

    def __init__(self) -> None:
        self._builds: dict[str, list[float | None]] = {}

    def announce(self, task_id: str, seconds: float | None) -> None:
        self._builds.setdefault(task_id, []).append(seconds)

    def builds(self, task_id: str) -> list[float | None]:
        return list(self._builds.get(task_id, ()))

    def forget(self, task_id: str) -> None:
        self._builds.pop(task_id, None)


class SolverActor:
    """One warm planner on a Ray node; one task at a time (CasADi is not thread-safe)."""

    def __init__(self, board_name: str) -> None:
        started = time.perf_counter()
        self._planner = start_planner()
        # By name, not by handle: a handle argument lives in the object store, and an
        # actor whose arguments were lost there cannot be restarted.
        self._board_name = board_name
        self._board: Any = None
        self._identity = (os.getpid(), socket.gethostname(), (time.perf_counter() - started) * 1e3)

    def ready(self) -> tuple[int, str, float]:
        """``(pid, host, warm_up_ms)``: answered once the solvers are built."""
        return self._identity

    def solve(
        self,
        task_id: str,
        kind: str,
        payload: dict,
        max_wall_s: float,
        terrains: Mapping[str, TerrainFile] | None = None,
    ) -> tuple:
        """``server.pool.worker.run_task``'s answer; builds go to the board as they happen."""
        announced = False

        def announce(seconds: float | None) -> None:
            nonlocal announced
            announced = True
            self._board_handle().announce.remote(task_id, seconds)

        answer = run_task(self._planner, task_id, kind, payload, max_wall_s, announce, terrains)
        if announced:
            self._board_handle().forget.remote(task_id)
        return answer

    def _board_handle(self) -> Any:
        if self._board is None:
            import ray  # Only ever called inside a Ray actor.

            self._board = ray.get_actor(self._board_name)
        return self._board
