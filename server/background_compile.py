"""Compiled solvers without asking: the service compiles what is missing in the background.

At start-up the service looks for the libraries of the default requests
(:func:`planner.compiled.compile_all.missing_count`, a few file checks). When
some are missing it runs ``firedrop compile-solvers`` as a child process at a
lower CPU priority, and logs its "n of N" lines; the workers keep solving on
CasADi's VM (the same plans, slower) and swap each library in as it lands.
A stopping service stops the child (Ctrl-C, so its temporary files go too).
``FIREDROP_BACKGROUND_COMPILE=false`` turns it off (the Docker image ships
the libraries; the test suite has no use for minutes of gcc).

The child compiles the default request's libraries first
(:mod:`planner.compiled.compile_all`); :class:`CompileProgress` counts what is cached
after each line it prints, for ``GET /readyz``'s ``solvers`` (the viewer's status
shows "solvers: 7 of 19 compiled").
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import os
import signal
import sys
import time
from dataclasses import dataclass, field

from planner.compiled.compile_all import library_counts, missing_count
from planner.model.scenario import Nodes
from schemas import SolverProgress

log = logging.getLogger("firedrop.server")

STOP_GRACE_S = 5.0
"""A child that has not stopped this long after Ctrl-C is killed."""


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


def _lower_priority() -> None:
    # The workers plan meanwhile: the compile takes the cores only when they are idle.
    os.nice(10)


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
        sys.executable,
        "-m",
        "firedrop",
        "compile-solvers",
        "--nodes",
        str(nodes.approach),
        str(nodes.release),
        str(nodes.recovery),
        stdout=asyncio.subprocess.PIPE,
        stderr=asyncio.subprocess.STDOUT,
        preexec_fn=_lower_priority,
        # Its own session: a Ctrl-C in the terminal reaches the service, which stops it.
        start_new_session=True,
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


async def _stop(child: asyncio.subprocess.Process) -> None:
    """Ctrl-C to the child's whole process group: gcc's own cc1 and as would outlive a
    signal to the child alone (they are gcc's children, not Python's)."""
    if child.returncode is None:
        _signal_group(child.pid, signal.SIGINT)
        try:
            await asyncio.wait_for(child.wait(), STOP_GRACE_S)
        except TimeoutError:
            child.kill()
            await child.wait()
    _signal_group(child.pid, signal.SIGKILL)  # whatever of the compile is still there
    log.info("background compile stopped with the service; it resumes at the next start")


def _signal_group(pgid: int, sig: signal.Signals) -> None:
    # The child leads its own session, so its process group has its pid.
    with contextlib.suppress(ProcessLookupError):  # the group has gone already
        os.killpg(pgid, sig)


def _words(nodes: Nodes) -> str:
    return f"{nodes.approach}/{nodes.release}/{nodes.recovery}"
