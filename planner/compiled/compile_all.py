"""Compile every solver a request meets, once per machine: ``firedrop compile-solvers``.

The service runs it in a background process at start-up when libraries are
missing (``FIREDROP_BACKGROUND_COMPILE``); the workers solve on CasADi's VM
meanwhile and swap each library in as it lands (:class:`planner.compiled.codegen.LibraryWatch`).
A lock in the cache directory keeps two compiles (two replicas, a user's
``compile-solvers``) from doing the same work at once.

The order serves the first plans: the re-flight steps (seconds; every plan's
verification flies them), then the problems of the default request (the immediate
release, as the viewer and a bare request ask: the free heading of its plan and of its
conventional drop, then their sweeps', then their fixed headings'), then the rest.
"""

from __future__ import annotations

import fcntl
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from planner.compiled import codegen
from planner.compiled.flights import Flights
from planner.compiled.problems import ProblemCache, request_shapes
from planner.model.release import RELEASE_MODELS
from planner.model.scenario import Nodes
from planner.ocp.layout import ProblemShape

FIRST_MODEL = "immediate"
"""The default request's release model: its problems are compiled first."""


def first_rank(shape: ProblemShape, sweep: bool) -> tuple[int, int]:
    """Where a problem comes in the compile: the default request's first, in the order a
    plan of it needs them (the free-heading problems its library start solves, its own and
    its conventional drop's; then the sweep's, which a search beyond the library solves;
    then the fixed heading's, a re-plan's); the rest after, as listed."""
    if shape.release_model != FIRST_MODEL:
        return (1, 0)
    use = 0 if shape.heading_free else (1 if sweep else 2)
    return (0, 2 * use + int(shape.envelope))


def library_keys(
    nodes: Nodes,
    conventional: bool = True,
    models: tuple[str, ...] = RELEASE_MODELS,
    site: bool = False,
    profiles: tuple[str, ...] = (),
) -> list[tuple[ProblemShape, bool]]:
    """The (shape, sweep) of every problem library of these node counts, one per library,
    in compile order (:func:`first_rank`); only those of the release ``models``; with
    ``site`` those of plans over a DEM too, and those in the wind ``profiles``
    (:func:`planner.compiled.problems.request_shapes`).

    At tiny node counts the sweep's problem has the fixed one's shape: one library
    serves both.
    """
    keys: dict[str, tuple[ProblemShape, bool]] = {}
    for shape, sweep in request_shapes(nodes, conventional, site, profiles):
        if shape.release_model in models:
            keys.setdefault(shape.key, (shape, sweep))
    return sorted(keys.values(), key=lambda key: first_rank(*key))


def missing_problems(
    nodes: Nodes,
    conventional: bool = True,
    models: tuple[str, ...] = RELEASE_MODELS,
    site: bool = False,
    profiles: tuple[str, ...] = (),
) -> list[tuple[ProblemShape, bool]]:
    """The (shape, sweep) of the problems whose library is not cached, in compile order."""
    return [
        (shape, sweep)
        for shape, sweep in library_keys(nodes, conventional, models, site, profiles)
        if codegen.cached_library(shape.key) is None
    ]


def library_counts(nodes: Nodes, conventional: bool = True) -> tuple[int, int, int, int]:
    """(cached, total, first cached, first total) of the libraries of these node counts:
    every problem's and the re-flight steps (one library set), the default request's
    counted apart (its problems and the re-flight steps)."""
    keys = library_keys(nodes, conventional)
    first = [shape for shape, sweep in keys if first_rank(shape, sweep)[0] == 0]
    flights = 1 if Flights().compiled else 0
    cached = sum(codegen.cached_library(shape.key) is not None for shape, _ in keys)
    first_cached = sum(codegen.cached_library(shape.key) is not None for shape in first)
    return cached + flights, len(keys) + 1, first_cached + flights, len(first) + 1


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
    nodes: Nodes,
    say: Callable[[str], None] = print,
    conventional: bool = True,
    models: tuple[str, ...] = RELEASE_MODELS,
    site: bool = False,
    profiles: tuple[str, ...] = (),
) -> int:
    """Compile what is not cached for these node counts (the problems of the release
    ``models``, with ``site`` those over a DEM too, those in the wind ``profiles``, and
    the re-flight steps, in those profiles too), saying "n of N" as each lands; returns
    how many libraries were compiled."""
    with compile_lock(say):
        # After the lock: what another compile finished meanwhile is not done again.
        problems = missing_problems(nodes, conventional, models, site, profiles)
        flights = Flights()
        in_profiles = [kind for kind in profiles if not flights.compiled_in(kind)]
        total = len(problems) + (0 if flights.compiled else 1) + len(in_profiles)
        first = sum(first_rank(*key)[0] == 0 for key in problems) + (0 if flights.compiled else 1)
        say(
            f"compiling {total} solver libraries for nodes {nodes.approach}/{nodes.release}/"
            f"{nodes.recovery} into {codegen.cache_dir()}, the default request's {first} first"
        )
        started = time.perf_counter()
        first_done = 0 if flights.compiled else _compile_flights(flights, total, say)
        cache = ProblemCache({}, max_shapes=3)  # one at a time: each is dropped once compiled
        for done, (shape, sweep) in enumerate(problems, start=first_done + 1):
            begun = time.perf_counter()
            cache.get(shape, sweep).compile()
            say(f"compiled {done} of {total}: {shape.key} in {time.perf_counter() - begun:.1f} s")
        for done, kind in enumerate(in_profiles, start=first_done + len(problems) + 1):
            begun = time.perf_counter()
            flights.compile_in(kind)
            say(
                f"compiled {done} of {total}: re-flight steps in a {kind} wind in "
                f"{time.perf_counter() - begun:.1f} s"
            )
        say(f"compiled solvers ready: {total} libraries in {time.perf_counter() - started:.1f} s")
        return total


def _compile_flights(flights: Flights, total: int, say: Callable[[str], None]) -> int:
    """The re-flight steps, first: seconds to compile, and every plan flies them."""
    begun = time.perf_counter()
    flights.compile()
    say(f"compiled 1 of {total}: re-flight steps in {time.perf_counter() - begun:.1f} s")
    return 1
