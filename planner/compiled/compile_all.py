"""Compile every solver a request meets, once per machine: ``firedrop compile-solvers``.

The service runs it in a background process at start-up when libraries are
missing (``FIREDROP_BACKGROUND_COMPILE``); the workers solve on CasADi's VM
meanwhile and swap each library in as it lands (:class:`planner.compiled.codegen.LibraryWatch`).
A lock in the cache directory keeps two compiles (two replicas, a user's
``compile-solvers``) from doing the same work at once.
"""

from __future__ import annotations

import fcntl
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from planner.compiled import codegen
from planner.compiled.flights import Flights
from planner.compiled.problems import ProblemCache, request_shapes
from planner.model.scenario import Nodes
from planner.ocp.layout import ProblemShape


def missing_problems(nodes: Nodes, conventional: bool = True) -> list[tuple[ProblemShape, bool]]:
    """The (shape, sweep) of the problems whose library is not cached, one per library.

    At tiny node counts the sweep's problem has the fixed one's shape: one library
    serves both.
    """
    missing: dict[str, tuple[ProblemShape, bool]] = {}
    for shape, sweep in request_shapes(nodes, conventional):
        if codegen.cached_library(shape.key) is None:
            missing.setdefault(shape.key, (shape, sweep))
    return list(missing.values())


def missing_count(nodes: Nodes, conventional: bool = True) -> int:
    """Libraries to compile for these node counts: problems, plus the re-flight steps."""
    return len(missing_problems(nodes, conventional)) + (0 if Flights().compiled else 1)


@contextmanager
def compile_lock(say: Callable[[str], None]) -> Iterator[None]:
    """Hold the cache's compile lock; wait (saying so) while another compile holds it."""
    directory = codegen.cache_dir()
    directory.mkdir(parents=True, exist_ok=True)
    with open(directory / ".compile.lock", "w") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            say(f"another compile holds {lock.name}: waiting for it")
            fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def compile_missing(
    nodes: Nodes, say: Callable[[str], None] = print, conventional: bool = True
) -> int:
    """Compile what is not cached for these node counts, saying "n of N" as each lands;
    returns how many libraries were compiled."""
    with compile_lock(say):
        # After the lock: what another compile finished meanwhile is not done again.
        problems = missing_problems(nodes, conventional)
        flights = Flights()
        total = len(problems) + (0 if flights.compiled else 1)
        say(
            f"compiling {total} solver libraries for nodes {nodes.approach}/{nodes.release}/"
            f"{nodes.recovery} into "
            f"{codegen.cache_dir()}"
        )
        started = time.perf_counter()
        cache = ProblemCache({}, max_shapes=3)  # one at a time: each is dropped once compiled
        for done, (shape, sweep) in enumerate(problems, start=1):
            begun = time.perf_counter()
            cache.get(shape, sweep).compile()
            say(f"compiled {done} of {total}: {shape.key} in {time.perf_counter() - begun:.1f} s")
        if not flights.compiled:
            begun = time.perf_counter()
            flights.compile()
            say(
                f"compiled {total} of {total}: re-flight steps in "
                f"{time.perf_counter() - begun:.1f} s"
            )
        say(f"compiled solvers ready: {total} libraries in {time.perf_counter() - started:.1f} s")
        return total
