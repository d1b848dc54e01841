"""Compiled solvers without asking: the service compiles what is missing in the background.

At start-up the service looks for the libraries of the default requests
(:func:`planner.compiled.compile_all.missing_count`, a few file checks). When
some are missing it runs ``firedrop compile-solvers`` as a child process at a
lower CPU priority, and logs its "n of N" lines; the workers keep solving on
CasADi's VM (the same plans, slower) and swap each library in as it lands.
``FIREDROP_BACKGROUND_COMPILE=false`` turns it off (the Docker image ships
the libraries; the test suite has no use for minutes of gcc).

The child compiles the default request's libraries first
(:mod:`planner.compiled.compile_all`); :class:`CompileProgress` counts what is cached
after each line it prints, for ``GET /readyz``'s ``solvers`` (the viewer's status
shows "solvers: 7 of 19 compiled").

Its lifecycle: the child (this module run as ``python -m server.background_compile``,
which compiles as ``firedrop compile-solvers`` does) stays in the service's process
group, so a signal to the group reaches it, and dies with the service however the
service ends: Linux sends it SIGTERM when the service dies (the parent-death signal,
kill -9 included), and a stopping service sends it SIGTERM itself. Either way it
stops the compiles it started (gcc's cc1 and as are its descendants: it is their
subreaper, so none is orphaned away from it) and exits; its temporary files go too.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import ctypes
import logging
import os
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from planner.compiled.compile_all import library_counts, missing_count
from planner.model.scenario import Nodes
from schemas import SolverProgress

log = logging.getLogger("firedrop.server")

STOP_GRACE_S = 5.0
"""A child that has not stopped this long after SIGTERM is killed, with what it started."""

_PR_SET_PDEATHSIG = 1
_PR_SET_CHILD_SUBREAPER = 36
_LIBC = ctypes.CDLL(None, use_errno=True) if sys.platform.startswith("linux") else None
"""Loaded before any fork: the child's pre-exec hook only calls into it."""


@dataclass
class CompileProgress:
    """The compiled solvers as ``/readyz`` reports them: the compile's state and what the
    cache holds (counted again after every line the compile prints)."""

    nodes: Nodes = field(default_factory=Nodes)
    state: str = "checking"
    detail: str = ""
    counts: tuple[int, int, int, int] = (0, 0, 0, 0)

    def recount(self) -> None:
        """What the cache holds now: a few file checks."""
        self.counts = library_counts(self.nodes)

    def follow(self, line: str) -> None:
        """A line of the compile: a library landed (recount), or what it does."""
        if line.startswith("compiled "):
            self.recount()
        self.detail = line

    def report(self) -> SolverProgress:
        compiled, total, first_compiled, first_total = self.counts
        return SolverProgress.model_validate(
            {
                "state": self.state,
                "compiled": compiled,
                "total": total,
                "first_compiled": first_compiled,
                "first_total": first_total,
                "detail": self.detail,
            }
        )


def _prctl(option: int, value: int) -> None:
    if _LIBC is not None:
        _LIBC.prctl(option, value, 0, 0, 0)


def _in_service() -> None:
    """The child's pre-exec hook: niced, and SIGTERM when the service dies (kill -9 too)."""
    # The workers plan meanwhile: the compile takes the cores only when they are idle.
    os.nice(10)
    _prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


async def compile_in_background(
    nodes: Nodes | None = None, progress: CompileProgress | None = None
) -> int | None:
    """Compile the missing libraries in a child; its exit code, or None when nothing was
    missing. Cancelling the task stops the child. ``progress`` follows it."""
    nodes = nodes or Nodes()
    progress = progress or CompileProgress(nodes)
    progress.recount()
    missing = missing_count(nodes)
    if missing == 0:
        progress.state = "cached"
        log.info("compiled solvers: every library for nodes %s is cached", _words(nodes))
        return None
    progress.state = "compiling"
    log.info(
        "compiling %d solver libraries in the background; the workers solve on CasADi's VM "
        "until each lands (same plans, slower)",
        missing,
    )
    started = time.monotonic()
    child = await asyncio.create_subprocess_exec(
        *_child_command(nodes),
        stdout=asyncio.subprocess.PIPE,
        stderr=asyncio.subprocess.STDOUT,
        preexec_fn=_in_service,
    )
    try:
        assert child.stdout is not None
        async for line in child.stdout:
            text = line.decode(errors="replace").rstrip()
            if text:
                progress.follow(text)
                log.info("background compile: %s", text)
        code = await child.wait()
    except asyncio.CancelledError:
        await _stop(child)
        raise
    progress.recount()
    progress.state = "done" if code == 0 else "failed"
    if code == 0:
        log.info("background compile done in %.0f s", time.monotonic() - started)
    else:
        log.warning(
            "background compile failed (exit %d): the workers stay on CasADi's VM; "
            "run `firedrop compile-solvers` to see why",
            code,
        )
    return code


def _child_command(nodes: Nodes) -> list[str]:
    """This module as the child: ``compile-solvers`` of these nodes, tied to this process."""
    sizes = (str(nodes.approach), str(nodes.release), str(nodes.recovery))
    return [sys.executable, "-m", __name__, "--parent", str(os.getpid()), "--nodes", *sizes]


async def _stop(child: asyncio.subprocess.Process) -> None:
    """SIGTERM to the child, which stops its compiles; past :data:`STOP_GRACE_S` it and
    whatever it started are killed."""
    if child.returncode is None:
        with contextlib.suppress(ProcessLookupError):
            child.send_signal(signal.SIGTERM)
        try:
            await asyncio.wait_for(child.wait(), STOP_GRACE_S)
        except TimeoutError:
            stray = descendants(child.pid)
            child.kill()
            _kill_all(stray)
            await child.wait()
    log.info("background compile stopped with the service; it resumes at the next start")


def descendants(pid: int) -> list[int]:
    """Every live process below ``pid`` (children, theirs, ...), read from /proc."""
    parents: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            state, parent = (entry / "stat").read_text().rsplit(")", 1)[1].split()[:2]
        except (OSError, ValueError):
            continue
        if state != "Z":  # a zombie is gone already, only not yet reaped
            parents.setdefault(int(parent), []).append(int(entry.name))
    found, todo = [], list(parents.get(pid, []))
    while todo:
        below = todo.pop()
        found.append(below)
        todo += parents.get(below, [])
    return found


def _kill_all(pids: list[int]) -> None:
    for pid in pids:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.kill(pid, signal.SIGKILL)


def _stop_on_signals() -> None:
    """In the child: SIGTERM (the service, or its death), SIGINT and SIGHUP stop the compile
    where it is (``KeyboardInterrupt``)."""

    def stop(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
        signal.signal(sig, stop)


def child_main(argv: list[str]) -> int:
    """The child: compile what is missing, as ``firedrop compile-solvers`` does, and leave
    nothing behind when stopped (see the module)."""
    parser = argparse.ArgumentParser(prog="python -m server.background_compile")
    parser.add_argument("--parent", type=int, required=True)
    parser.add_argument("--nodes", type=int, nargs=3, required=True)
    args = parser.parse_args(argv)
    _prctl(_PR_SET_CHILD_SUBREAPER, 1)  # gcc's children come to us if gcc dies first
    _stop_on_signals()
    try:
        if os.getppid() != args.parent:
            return 130  # The service died before the parent-death signal was set.
        from planner.compiled.compile_all import compile_missing

        compile_missing(Nodes(*args.nodes), lambda line: print(line, flush=True))
    except KeyboardInterrupt:
        # What was compiled is kept (each library lands whole); the next start goes on.
        print("compile-solvers stopped; the libraries compiled so far are kept", flush=True)
        return 130
    finally:
        _stop_descendants()
    return 0


def _stop_descendants() -> None:
    """In the child: kill and reap whatever it started, gcc's orphans included."""
    for _ in range(100):
        stray = descendants(os.getpid())
        if not stray:
            return
        _kill_all(stray)
        with contextlib.suppress(ChildProcessError):
            while os.waitpid(-1, os.WNOHANG)[0]:
                pass
        time.sleep(0.05)


def _words(nodes: Nodes) -> str:
    return f"{nodes.approach}/{nodes.release}/{nodes.recovery}"


if __name__ == "__main__":
    sys.exit(child_main(sys.argv[1:]))
