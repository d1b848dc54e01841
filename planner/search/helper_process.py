"""The helper's side of :mod:`planner.search.helper`: a child process that solves on request.

Run as ``python -m planner.search.helper_process`` by :class:`SolveHelper`; it
reads the planner's IPOPT options, then one pickled task at a time, and
answers each on its original stdout.
"""

from __future__ import annotations

import math
import os
import pickle
import sys
from typing import Any

from planner.compiled.deadline import solving_until
from planner.compiled.problems import ProblemCache
from planner.model.release.base import import_registering_modules
from planner.search.helper import WARMED, die_with_parent
from planner.search.sweep import HeadingSweep


def serve() -> int:
    """The helper's loop: the planner's IPOPT options, then one task in, one answer out
    (a warm-up's is :data:`WARMED`), each under the stop its planner sent
    (:mod:`planner.compiled.deadline`), until the pipe closes."""
    die_with_parent()  # mid-solve too: a killed worker takes its helper along
    import_registering_modules()  # the parent's release models from outside the planner
    # The protocol owns the original stdout; anything printed (CasADi, IPOPT) goes to stderr.
    answers = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)
    tasks = sys.stdin.buffer
    try:
        # It solves and walks what it is handed, on problems built as the planner's own.
        problems = ProblemCache(pickle.load(tasks))
    except EOFError:
        return 0
    sweep = HeadingSweep(problems, helper=None)
    while True:
        try:
            message = pickle.load(tasks)
        except EOFError:
            return 0
        task, args, kwargs, *stop = message
        answer: Any
        try:
            with solving_until(stop[0] if stop else math.inf):
                answer = _answer(problems, sweep, task, args, kwargs)
        except Exception as exc:  # noqa: BLE001 - sent back; the planner solves it itself
            answer = RuntimeError(f"{type(exc).__name__}: {exc}")
        try:
            pickle.dump(answer, answers, protocol=pickle.HIGHEST_PROTOCOL)
            answers.flush()
        except OSError:
            return 0  # the planner is gone


def _answer(
    problems: ProblemCache, sweep: HeadingSweep, task: str, args: tuple, kwargs: dict
) -> Any:
    """The answer to one task (a warm-up's is :data:`WARMED`)."""
    if task == "warm_up":
        for shape, on_sweep_mesh, variant in args[0]:
            problem = problems.get(shape, on_sweep_mesh)
            if variant:
                problem.variant(variant)
        return WARMED
    if task == "solve":
        shape, on_sweep_mesh, *rest = args
        return problems.get(shape, on_sweep_mesh).solve(*rest, **kwargs)
    return sweep.walk(*args, **kwargs)


if __name__ == "__main__":
    raise SystemExit(serve())
