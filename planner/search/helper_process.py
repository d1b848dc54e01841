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
from planner.model.release.base import import_registering_modules
from planner.search.drop_planner import Planner
from planner.search.helper import WARMED, die_with_parent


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
        # It solves and walks what it is handed; it never searches, so no library.
        planner = Planner(ipopt=pickle.load(tasks), helper=False, library=False)
    except EOFError:
        return 0
    while True:
        try:
            message = pickle.load(tasks)
        except EOFError:
            return 0
        task, args, kwargs, *stop = message
        answer: Any
        try:
            with solving_until(stop[0] if stop else math.inf):
                answer = _answer(planner, task, args, kwargs)
        except Exception as exc:  # noqa: BLE001 - sent back; the planner solves it itself
            answer = RuntimeError(f"{type(exc).__name__}: {exc}")
        try:
            pickle.dump(answer, answers, protocol=pickle.HIGHEST_PROTOCOL)
            answers.flush()
        except OSError:
            return 0  # the planner is gone


def _answer(planner: Planner, task: str, args: tuple, kwargs: dict) -> Any:
    """The answer to one task (a warm-up's is :data:`WARMED`)."""
    if task == "warm_up":
        for shape, sweep, variant in args[0]:
            problem = planner.problem(shape, sweep)
            if variant:
                problem.variant(variant)
        return WARMED
    if task == "solve":
        shape, sweep, *rest = args
        return planner.problem(shape, sweep).solve(*rest, **kwargs)
    return planner.walk(*args, **kwargs)


if __name__ == "__main__":
    raise SystemExit(serve())
