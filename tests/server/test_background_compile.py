"""The service compiles missing solver libraries in a niced child, the default request's
first, logs "n of N" and counts them for /readyz, and stops it when the service stops;
with every library cached it starts none."""

import asyncio
import contextlib
import logging
import os
import signal
import time
from pathlib import Path

import pytest

from planner.compiled import codegen
from planner.compiled.compile_all import (
    first_rank,
    library_counts,
    library_keys,
    missing_count,
    missing_problems,
)
from planner.model.scenario import Nodes
from planner.planner import Planner
from server.background_compile import CompileProgress, compile_in_background

NODES = Nodes(4, 2, 4)
"""The smallest nodes a request takes: gcc's time on a problem's library grows with them
(the compile tests' libraries are compiled for real, from an empty cache)."""


def _children_with(cache: Path) -> list[int]:
    """Processes whose environment names this test's cache (the compile child)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                environ = (entry / "environ").read_bytes()
            except OSError:
                continue
            if f"FIREDROP_SOLVER_CACHE={cache}".encode() in environ.split(b"\0"):
                found.append(int(entry.name))
    return found


def test_missing_libraries_are_listed_once_each_with_the_conventional_drop(tmp_path, monkeypatch):
    monkeypatch.setenv("FIREDROP_SOLVER_CACHE", str(tmp_path))
    plain = missing_problems(Nodes(), conventional=False)
    both = missing_problems(Nodes(), conventional=True)
    keys = [shape.key for shape, _ in both]
    assert len(keys) == len(set(keys))
    assert {shape.key for shape, _ in plain} < set(keys)
    assert all(shape.envelope for shape, _ in both if shape.key not in {s.key for s, _ in plain})
    # A library that lands is no longer missing.
    first = next(shape for shape, _ in plain if shape.key == both[0][0].key)
    codegen.library_path(first.key).parent.mkdir(parents=True, exist_ok=True)
    codegen.library_path(first.key).touch()
    assert missing_count(Nodes()) == len(both)  # flights (1) still missing, one problem less


def test_the_compile_runs_in_a_child_says_n_of_n_and_stops_with_the_service(
    tmp_path, monkeypatch, caplog
):
    monkeypatch.setenv("FIREDROP_SOLVER_CACHE", str(tmp_path))
    expected = missing_count(NODES)
    caplog.set_level(logging.INFO, logger="firedrop.server")
    progress = CompileProgress(NODES)

    async def scenario() -> None:
        task = asyncio.create_task(compile_in_background(NODES, progress))
        for _ in range(1200):  # the first library: seconds at 4 nodes, longer under load
            await asyncio.sleep(0.25)
            if "compiled 2 of" in caplog.text:
                break
        assert _children_with(tmp_path), "no compile child is running"
        # Counted as they land, for /readyz: the re-flight steps and one problem so far.
        report = progress.report()
        assert report.state == "compiling" and report.total == expected
        assert report.compiled >= 2 and report.first_compiled >= 2
        # Stop it while gcc runs (the child, gcc and its cc1): the case a signal to the
        # child alone left cc1 compiling on.
        for _ in range(2400):
            if len(_children_with(tmp_path)) >= 3:
                break
            await asyncio.sleep(0.05)
        assert len(_children_with(tmp_path)) >= 3, "gcc never ran under the compile child"
        task.cancel()
        with pytest.raises(asyncio.CancelledError):
            await task

    asyncio.run(scenario())
    assert f"compiling {expected} solver libraries in the background" in caplog.text
    # The re-flight steps first (every plan flies them), then the default request's
    # refinement problem: the immediate release, heading free.
    assert f"background compile: compiled 1 of {expected}: re-flight steps" in caplog.text
    assert f"background compile: compiled 2 of {expected}: drop_immediate_4_0_4_free" in (
        caplog.text
    )
    assert "background compile stopped with the service" in caplog.text
    assert "Traceback" not in caplog.text
    # Nothing of the compile is left: not the child, nor gcc's cc1 and as under it
    # (killed ones may take a moment to leave /proc).
    give_up = time.monotonic() + 5.0
    while _children_with(tmp_path) and time.monotonic() < give_up:
        time.sleep(0.05)
    assert _children_with(tmp_path) == []
    assert list(tmp_path.glob("*.so")), "the library compiled before the stop is kept"
    assert not list(tmp_path.glob("*.part")), "no half-written library is left"


def test_nothing_is_started_when_every_library_is_cached(tmp_path, monkeypatch, caplog):
    monkeypatch.setenv("FIREDROP_SOLVER_CACHE", str(tmp_path))
    tmp_path.mkdir(exist_ok=True)
    for shape, _ in missing_problems(NODES):
        codegen.library_path(shape.key).touch()
    for model in ("immediate", "pump", "bucket"):
        codegen.library_path(f"flight_{model}").touch()
    caplog.set_level(logging.INFO, logger="firedrop.server")
    assert asyncio.run(compile_in_background(NODES)) is None
    assert "every library for nodes 4/2/4 is cached" in caplog.text
    assert _children_with(tmp_path) == []


def test_the_default_requests_libraries_come_first_and_are_the_ones_it_plans_on(
    tmp_path, monkeypatch
):
    monkeypatch.setenv("FIREDROP_SOLVER_CACHE", str(tmp_path))
    keys = library_keys(Nodes())
    first = [shape.key for shape, sweep in keys if first_rank(shape, sweep)[0] == 0]
    assert [shape.key for shape, _ in keys][: len(first)] == first
    # What a plan of the default request builds comes first of all: the release model's
    # free-heading problems, its own and its conventional drop's.
    planner = Planner(helper=False)
    planner.plan({"payload": {"mass_kg": 0.85}, "risk": {"samples": 0}}, max_wall_s=30.0)
    built = {shape.key for (shape, _), _ in planner.problems.items()}
    assert built and set(first[: len(built)]) == built
    assert all(key.startswith("drop_immediate_") for key in first) and len(first) == 6
    assert library_counts(Nodes()) == (0, len(keys) + 1, 0, len(first) + 1)


def _compiles(cache: Path) -> list[int]:
    """The background compile children running for this cache."""
    found = []
    for pid in _children_with(cache):
        try:
            command = Path(f"/proc/{pid}/cmdline").read_bytes()
        except OSError:
            continue
        if b"server.background_compile" in command or b"compile-solvers" in command:
            found.append(pid)
    return found


def _compilers(cache: Path) -> list[int]:
    """gcc and its passes (cc1, as) running for this cache."""
    found = []
    for pid in _children_with(cache):
        try:
            program = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")[0]
        except OSError:
            continue
        if Path(program.decode(errors="replace")).name in ("gcc", "cc", "cc1", "as", "collect2"):
            found.append(pid)
    return found


def _wait_for(condition, timeout_s: float, step_s: float = 0.1) -> bool:
    give_up = time.monotonic() + timeout_s
    while time.monotonic() < give_up:
        if condition():
            return True
        time.sleep(step_s)
    return condition()


def test_nothing_outlives_a_kill_9_of_the_service_and_a_restart_compiles_once(
    make_server, tmp_path
):
    """Issue 38: each kill -9 left its ``firedrop compile-solvers`` running under PID 1,
    and each restart started another. Now the compile (and gcc under it), the workers
    and their helpers all go with the service, and the restart runs one compile."""
    cache = tmp_path / "cache"
    env = {"FIREDROP_BACKGROUND_COMPILE": "true", "FIREDROP_SOLVER_CACHE": str(cache)}
    try:
        first = make_server("data", env=env).start()
        # gcc under the compile child: they all carry the cache's name in their environment.
        assert _wait_for(lambda: _compilers(cache), 600), first.log()
        assert len(_compiles(cache)) == 1
        first.kill()
        # At once: the parent-death signal, not the end of the library gcc is on.
        assert _wait_for(lambda: not _children_with(cache), 5), _children_with(cache)

        again = make_server("data", env=env, log_name="again.log").start()
        assert _wait_for(lambda: len(_compiles(cache)) == 1, 120), again.log()
        time.sleep(2.0)
        assert len(_compiles(cache)) == 1
        again.stop()
        assert _wait_for(lambda: not _children_with(cache), 30), _children_with(cache)
    finally:  # Whatever a failure left, this test's cache names it.
        for pid in _children_with(cache):
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)
