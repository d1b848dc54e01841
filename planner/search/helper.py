"""A second process that solves drop NLPs while the planner goes on: one plan, two cores.

CasADi holds Python's GIL through a solve, so threads cannot overlap two
solves; a process can. The heading search hands the helper one of the
sweep's two walks away from its start heading, and the refinement from the
envelope guess (the longest solve of a plan) while it runs the second
opinions and the refinement from the sweep itself.
Both results are the ones the planner would compute alone, in the same
order of preference: the helper changes when a plan is ready, never which.

The helper is a plain child process running
:func:`planner.search.helper_process.serve` (not a
``multiprocessing`` one, which the service's daemonic workers may not have).
It talks pickles over its own pipes, builds the problems it is asked for
once (compiled libraries when the cache has them) and exits when its parent
closes the pipe or dies. Anything wrong with it (it died, it sent garbage,
it took longer than a solve can) is logged, the helper is dropped, and the
planner solves that problem itself; the next plan starts a fresh helper.
"""

from __future__ import annotations

import ctypes
import logging
import os
import pickle
import select
import signal
import subprocess
import sys
from pathlib import Path
from typing import IO, Any

from planner.compiled.deadline import current_stop
from planner.model.release.base import MODULES_VARIABLE, registering_modules
from planner.ocp.layout import SolverKey

log = logging.getLogger("firedrop.planner")

_PR_SET_PDEATHSIG = 1
WARMED = "warmed"
"""The helper's answer to a warm-up."""
ANSWER_TIMEOUT_S = 30.0
"""Longer than any solve (IPOPT stops at 2 s wall time) plus the problem's first build."""


class SolveHelper:
    """The client side: submit one solve, do other work, collect its result.

    Parameters
    ----------
    ipopt
        The planner's extra IPOPT options (:class:`planner.Planner`): the helper's
        problems are built as the planner's own.
    """

    def __init__(self, ipopt: dict[str, Any]) -> None:
        self._ipopt = ipopt
        self._process: subprocess.Popen | None = None
        self._answers: _UnbufferedAnswers | None = None
        self._pending = False
        self._warming = 0  # warm-ups sent and not yet done
        self._sent: set[SolverKey] = set()  # this process's
        self._ticket = 0  # the number of the last task sent for an answer

    def _start(self) -> None:
        # The planner package's parent on the path: the helper imports what we run.
        root = str(Path(__file__).resolve().parents[2])
        # Release models registered outside the planner: the helper imports them too.
        modules = registering_modules()
        roots = (root, *(entry for _, entry in modules), os.environ.get("PYTHONPATH"))
        path = os.pathsep.join(p for p in dict.fromkeys(roots) if p)
        self._process = subprocess.Popen(
            [sys.executable, "-m", "planner.search.helper_process"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            env={
                **os.environ,
                "PYTHONPATH": path,
                MODULES_VARIABLE: ",".join(name for name, _ in modules),
            },
        )
        assert self._process.stdout is not None
        self._answers = _UnbufferedAnswers(self._process.stdout)
        pickle.dump(self._ipopt, self._pipes()[0])

    def _pipes(self) -> tuple[IO[bytes], _UnbufferedAnswers]:
        """The running helper's stdin and its answers (both pipes, by :meth:`_start`)."""
        assert self._process is not None and self._answers is not None
        stdin = self._process.stdin
        assert stdin is not None
        return stdin, self._answers

    def warm_up(self, solvers: list[SolverKey]) -> None:
        """Start the helper and have it build these (shape, sweep, variant) solvers now.

        Until it has, :meth:`submit` declines: a plan does not wait for the
        helper's builds (seconds on CasADi's VM), it solves alone meanwhile.
        """
        if self._send(("warm_up", (solvers,), {}), answered=False):
            self._warming += 1
            self._sent.update(solvers)

    def prepare(self, solvers: list[SolverKey]) -> None:
        """:meth:`warm_up` for those of ``solvers`` this helper was never sent: a plan's own
        before its search, so a cold planner's helper builds them while the planner does."""
        new = [solver for solver in solvers if solver not in self._sent]
        if new:
            self.warm_up(new)

    def submit(self, task: str, *args: Any, **kwargs: Any) -> bool:
        """Hand the helper a task; False if it could not take it (then do it yourself).

        ``"solve"``: ``(shape, sweep, values, guess, **solve options)``, the planner's
        ``problem(shape, sweep).solve(values, guess, ...)``. ``"walk"``: the arguments of
        :meth:`planner.Planner.walk`.
        """
        # The helper's solves stop where this process's do (planner.compiled.deadline).
        return self._warmed() and self._send((task, args, kwargs, current_stop()))

    @property
    def ticket(self) -> int:
        """The number of the task just submitted, for :meth:`result`."""
        return self._ticket

    def result(self, ticket: int | None = None) -> Any:
        """The submitted task's result; None if the helper failed (it is dropped), or if
        ``ticket`` is given and that task's answer is no longer the one pending (a later
        task was sent meanwhile, which discards an answer nobody collected)."""
        if ticket is not None and (ticket != self._ticket or not self._pending):
            return None
        return self._receive()

    def _warmed(self) -> bool:
        """Whether every warm-up is done (collects their answers without waiting)."""
        while self._warming and self._process is not None:
            try:
                _, answers = self._pipes()
                ready, _, _ = select.select([answers], [], [], 0.0)
                if not ready:
                    return False
                answer = pickle.load(answers)
            except (OSError, EOFError, pickle.UnpicklingError) as exc:
                self._drop(f"died warming up ({exc!r})")
                return False
            if answer != WARMED:
                log.warning("solver helper: its warm-up failed (%r); it builds on demand", answer)
            self._warming -= 1
        return True

    def _send(self, message, answered: bool = True) -> bool:
        if self._pending:
            self._receive()  # a result nobody collected (the plan failed meanwhile)
        try:
            if self._process is None or self._process.poll() is not None:
                self._warming = 0  # a new process: the old one's warm-ups are gone
                self._sent.clear()
                self._start()
            tasks, _ = self._pipes()
            pickle.dump(message, tasks, protocol=pickle.HIGHEST_PROTOCOL)
            tasks.flush()
        except (OSError, pickle.PicklingError) as exc:
            self._drop(f"could not send it a task ({exc})")
            return False
        self._pending = answered
        self._ticket += answered
        return True

    def _receive(self):
        self._pending = False
        if self._process is None:
            return None
        try:
            _, answers = self._pipes()
            ready, _, _ = select.select([answers], [], [], ANSWER_TIMEOUT_S)
            if not ready:
                self._drop(f"gave no answer in {ANSWER_TIMEOUT_S:.0f} s")
                return None
            answer = pickle.load(answers)
        except (OSError, EOFError, pickle.UnpicklingError) as exc:
            self._drop(f"died or sent garbage ({exc!r})")
            return None
        if isinstance(answer, BaseException):
            log.warning("solver helper: the solve raised %r; solving it here", answer)
            return None
        return answer

    def _drop(self, why: str) -> None:
        log.warning("solver helper %s; solving here, a new helper next time", why)
        self.close()

    def close(self) -> None:
        """Stop the helper (it exits when its pipe closes)."""
        process, self._process, self._pending, self._warming = self._process, None, False, 0
        self._answers = None
        if process is None:
            return
        for stream in (process.stdin, process.stdout):
            try:
                if stream is not None:
                    stream.close()
            except OSError:
                pass  # already broken: the process is gone or going
        try:
            process.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


class _UnbufferedAnswers:
    """The helper's stdout read past Python's buffer, so that ``select`` sees every answer
    not yet read. Through the buffered reader, one read took two warm-up answers that had
    arrived together: the second sat in the buffer, select never reported it, and the
    planner waited for a warm-up that was done, solving alone for its whole life."""

    def __init__(self, stdout: IO[bytes]) -> None:
        self._raw: Any = getattr(stdout, "raw", stdout)  # Popen's pipe is a BufferedReader

    def fileno(self) -> int:
        return self._raw.fileno()

    def read(self, size: int = -1) -> bytes:
        """``size`` bytes (fewer only at the end of the stream), as pickle expects."""
        if size < 0:
            return self._raw.read()
        out = bytearray()
        while len(out) < size:
            chunk = self._raw.read(size - len(out))
            if not chunk:
                break
            out += chunk
        return bytes(out)

    def readinto(self, buffer: Any) -> int:
        view = memoryview(buffer).cast("B")
        done = 0
        while done < len(view):
            count = self._raw.readinto(view[done:])
            if not count:
                break
            done += count
        return done

    def readline(self) -> bytes:
        out = bytearray()
        while not out.endswith(b"\n"):
            chunk = self._raw.read(1)
            if not chunk:
                break
            out += chunk
        return bytes(out)


def die_with_parent() -> None:
    """Ask Linux to SIGKILL this process when its parent dies (kill -9 included)."""
    if not sys.platform.startswith("linux"):
        return
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):
        pass  # not Linux after all: the closed pipe still ends the helper when idle
