"""The body of one solver worker process: build the solvers once, then plan on request.

The parent talks to it over a ``multiprocessing`` pipe:

- it sends ``("ready", pid, warm_up_ms)`` once its solvers are built, or
  ``("failed", text)`` and exits;
- then, for each ``(task_id, kind, payload, max_wall_s, terrains)`` it receives (the
  files of the DEMs the request names, ``server.pool.base.TerrainFile`` by id), it
  may send ``(task_id, "building", None, 0.0)`` before each problem it builds and
  ``(task_id, "building", seconds, 0.0)`` once built, and answers
  ``(task_id, "ok", plan_dict, solve_ms)``,
  ``(task_id, "scenario", {loc, message, value, limit}, solve_ms)`` or
  ``(task_id, "error", text, solve_ms)``;
- from a thread of its own, ``(None, "heartbeat", None, 0.0)`` every :data:`HEARTBEAT_S`;
- ``None`` or a closed pipe ends it.

CasADi and IPOPT are not thread-safe, so each worker is a process with its
own planner. This module must not import FastAPI: it is the spawn target. The Ray
pool's actors (``server.pool.ray_actor``) run the same ``start_planner`` and ``run_task``.
"""

from __future__ import annotations

import os
import signal
import threading
import time
import traceback
from collections.abc import Callable, Mapping
from multiprocessing.connection import Connection
from typing import Any

HEARTBEAT_S = 0.5
"""How often a worker says it is alive (``server.pool.processes`` watches for it)."""

SOLVE_STOP_SLACK_S = 0.5
"""Every solve of a task stops this long past its deadline (planner.compiled.deadline):
the search's own slack for a walk that solved nothing (UNSOLVED_SLACK_S), so the plan is
answered before the pool's kill at the deadline plus its grace (3 s by default)."""


def _solve(
    planner: Any, kind: str, payload: dict, max_wall_s: float, terrains: Mapping[str, Any]
) -> Any:
    from planner.compiled.deadline import solving_until  # after limit_threads (numpy)

    with solving_until(time.perf_counter() + max_wall_s + SOLVE_STOP_SLACK_S):
        dems = _read_dems(terrains)
        if kind == "plan":
            return planner.plan(payload["request"], max_wall_s=max_wall_s, dems=dems)
        # The stored plan and the re-plan request as JSON: validated here, at the process edge.
        # A re-plan's terrains are its previous plan's DEM (server.job_terrains.dem_ids).
        asked = {key: payload[key] for key in ("state", "wind", "risk") if payload.get(key)}
        return planner.replan(payload["previous_plan"], asked, max_wall_s=max_wall_s, dems=dems)


def _read_dems(terrains: Mapping[str, Any]) -> dict[str, Any]:
    """The DEMs handed with a task (``TerrainFile`` by id), read as the planner takes them.

    Read here, in the worker, from the file the upload stored: the one reader the upload
    was checked with, so what was accepted then reads the same now.
    """
    if not terrains:
        return {}
    from planner import DemError, ScenarioError, read_dem

    dems = {}
    for dem_id, file in terrains.items():
        try:
            dems[dem_id] = read_dem(file.tiff, vertical_datum=file.vertical_datum)
        except DemError as exc:  # Stored by a firedrop that checked less: say so by name.
            raise ScenarioError(
                "environment.terrain.dem_id",
                f"the stored DEM {dem_id} no longer reads ({exc.loc}: {exc.message}); "
                "upload it again",
                dem_id,
            ) from None
    return dems


def limit_threads() -> None:
    """One worker per core is the plan: BLAS or OpenMP threads on top would only
    make the workers fight over the same cores. Call it before the planner is imported:
    numpy's OpenBLAS reads the limits once when it loads (imported first, it ran two
    threads on two cores)."""
    for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(name, "1")


def start_planner() -> Any:
    """A warm planner, in a process that dies with its parent: every problem of the
    default request (or of FIREDROP_WARM_UP_NODES) built.

    Ctrl-C in a terminal, and systemd's SIGTERM, reach the whole process group; the pool
    decides when workers stop (it gives their work back first), so SIGINT and SIGTERM are
    ignored and a solve in flight is not torn down mid-answer.
    """
    limit_threads()
    from planner import Planner
    from planner.search.helper import die_with_parent  # the planner's helper dies the same way

    die_with_parent()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    planner = Planner()
    planner.warm_up(warm_up_nodes())
    return planner


WARM_UP_NODES_VARIABLE = "FIREDROP_WARM_UP_NODES"


def warm_up_nodes() -> Any:
    """The ``Nodes`` of FIREDROP_WARM_UP_NODES (``approach,release,recovery``), None if unset.

    The service checks the setting at start (server.core.config); a test suite whose
    requests are small warms its workers for those (a third of the default's seconds).
    """
    from schemas import Nodes
    from server.core.config import warm_up_nodes_problem

    parts = [part.strip() for part in os.environ.get(WARM_UP_NODES_VARIABLE, "").split(",")]
    if not any(parts):
        return None
    approach, release, recovery = warm_up_nodes_problem(parts)  # the service's one check
    return Nodes(approach=approach, release=release, recovery=recovery)


def run_task(
    planner: Any,
    task_id: str,
    kind: str,
    payload: dict,
    max_wall_s: float,
    announce: Callable[[float | None], None],
    terrains: Mapping[str, Any] | None = None,
) -> tuple:
    """Solve one task: ``(task_id, "ok" | "scenario" | "error", body, solve_ms)``.

    ``terrains``: the files of the DEMs the request names (``TerrainFile`` by id).

    ``announce`` is called with None before each problem the plan builds and with
    its seconds once built, so the pool does not count a build (once per shape, as
    long as the machine makes it) against the plan's deadline. Never raises for the
    planner's sake.
    """
    from planner import ScenarioError

    planner.problems.on_build = lambda shape, sweep, seconds: announce(seconds)
    t0 = time.perf_counter()
    try:
        result = _solve(planner, kind, payload, max_wall_s, terrains or {})
        answer: tuple = (task_id, "ok", result.to_dict())
    except ScenarioError as exc:
        details = {"loc": exc.loc, "message": exc.message, "value": exc.value, "limit": exc.limit}
        answer = (task_id, "scenario", details)
    except Exception as exc:  # A planner bug must not kill the worker.
        text = f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}"
        answer = (task_id, "error", text)
    return (*answer, (time.perf_counter() - t0) * 1e3)


def worker_main(conn: Connection) -> None:
    """Entry point of a worker process (``multiprocessing`` spawn target)."""
    started = time.perf_counter()
    try:
        planner = start_planner()
    except BaseException as exc:  # Report any start failure, then exit.
        conn.send(("failed", f"{type(exc).__name__}: {exc}"))
        conn.close()
        return
    conn.send(("ready", os.getpid(), (time.perf_counter() - started) * 1e3))
    sending = threading.Lock()  # one message at a time: the answers and the heartbeat

    def send(message: tuple) -> None:
        with sending:
            conn.send(message)

    threading.Thread(target=_beat, args=(send,), name="heartbeat", daemon=True).start()
    while True:
        try:
            message = conn.recv()
        except (EOFError, OSError):
            return
        if message is None:
            return
        task_id, kind, payload, max_wall_s, terrains = message

        def announce(seconds: float | None, task: str = task_id) -> None:
            send((task, "building", seconds, 0.0))

        answer = run_task(planner, task_id, kind, payload, max_wall_s, announce, terrains)
        try:
            send(answer)
        except (OSError, ValueError, TypeError) as exc:
            # An unpicklable value in the answer would otherwise leave the parent waiting.
            send((task_id, "error", f"cannot send the answer: {exc}", 0.0))


def _beat(send: Callable[[tuple], None]) -> None:
    """Say "alive" every :data:`HEARTBEAT_S`, solving or not, until the pipe closes. The
    solves let this thread run (a plan's longest pause is a fraction of a second), so a
    worker whose heartbeat stops is stopped (SIGSTOP), hung or deadlocked."""
    while True:
        try:
            send((None, "heartbeat", None, 0.0))
        except (OSError, ValueError):
            return
        time.sleep(HEARTBEAT_S)
