"""The compiled problems a planner has met, by shape and tolerance: built once, at most N kept.

Each compiled problem holds its NLP, its IPOPT solvers and their buffers, and
a worker never gives that memory back by itself, so the cache keeps the
``FIREDROP_MAX_SHAPES`` most recently used problems and drops the oldest
(bench/README.md has the memory one costs).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import gc
import os
import time
from collections import OrderedDict
from collections.abc import Callable, Iterator
from dataclasses import replace
from typing import Any

from planner.compiled import codegen
from planner.compiled.deadline import extend_stop
from planner.compiled.solver_options import FULL_VARIANTS, SWEEP_IPOPT, SWEEP_VARIANTS
from planner.compiled.solvers import CompiledProblem
from planner.model.release import RELEASE_MODELS
from planner.model.scenario import Nodes, Scenario
from planner.ocp.layout import ProblemShape, SolverKey
from planner.ocp.values import shape_for, sweep_nodes
from planner.terrain.site import PROFILE_SAMPLES

MAX_SHAPES_VARIABLE = "FIREDROP_MAX_SHAPES"
DEFAULT_MAX_SHAPES = 16
"""Compiled problems kept per process: the warm-up's 9 (3 release models x requested
fixed-heading, requested heading-free and sweep) and 7 more: 35-70 MB each at 100-200
nodes (bench/problems/bench_shape_memory.py), so about 0.7 GB at most on top of the warm-up."""

MIN_MAX_SHAPES = 3
"""One plan uses up to 3 problems at once (requested fixed and free heading, sweep)."""

Key = tuple[ProblemShape, bool]


def max_shapes_from_env() -> int:
    """``FIREDROP_MAX_SHAPES`` as a count (the service validates it; here a bad one is an error)."""
    text = os.environ.get(MAX_SHAPES_VARIABLE, "").strip()
    if not text:
        return DEFAULT_MAX_SHAPES
    value = int(text)
    if value < MIN_MAX_SHAPES:
        raise ValueError(
            f"{MAX_SHAPES_VARIABLE}={value}: at least {MIN_MAX_SHAPES} (one plan uses 3 problems)"
        )
    return value


def _trim_heap() -> None:
    """Hand freed heap pages back to the system (glibc keeps them otherwise)."""
    name = ctypes.util.find_library("c")
    libc = ctypes.CDLL(name) if name else None
    trim = getattr(libc, "malloc_trim", None)
    if trim is not None:
        trim(0)


def request_shapes(
    nodes: Nodes, conventional: bool = False, site: bool = False, profiles: tuple[str, ...] = ()
) -> list[Key]:
    """The (shape, sweep) of every problem a request with these node counts meets, per
    release model: fixed and free heading, the sweep's; with ``conventional`` also those
    of its conventional drop (the envelope's, :mod:`planner.safety.conventional`); with
    ``site`` also those of a plan over a DEM, which solves fixed headings only, each with
    its corridor's ground profile (:mod:`planner.search.site_heading`): the requested
    mesh's and the sweep's; and for each wind profile model of ``profiles``
    (:func:`planner.airspace.wind_profile.profile_kind`) the plane's problems in it."""
    keys: list[Key] = []
    for model in RELEASE_MODELS:
        request = {"payload": {"mass_kg": 1.0, "release": {"model": model}}}
        scenario = replace(Scenario.from_dict(request), nodes=nodes)
        for envelope in (False, True) if conventional else (False,):
            scenario = replace(scenario, within_envelope=envelope)
            fixed = shape_for(scenario, nodes, False)
            sweep = shape_for(scenario, sweep_nodes(nodes), False)
            plane = [(fixed, False), (shape_for(scenario, nodes, True), False), (sweep, True)]
            keys += plane
            keys += [(replace(k, wind_profile=kind), s) for kind in profiles for k, s in plane]
            if site:
                keys.append((replace(fixed, terrain_samples=PROFILE_SAMPLES), False))
                keys.append((replace(sweep, terrain_samples=PROFILE_SAMPLES), True))
    return keys


class ProblemCache:
    """Compiled problems by (shape, sweep), least recently used dropped beyond ``max_shapes``.

    Sweep problems solve to a looser tolerance (they only rank headings; the
    refinement solves to the full one).

    Parameters
    ----------
    ipopt
        Extra IPOPT options of every problem.
    max_shapes
        Problems kept; default ``FIREDROP_MAX_SHAPES`` or :data:`DEFAULT_MAX_SHAPES`.
    on_build
        Called with (shape, sweep, None) before a problem is built and with
        (shape, sweep, seconds) once it is (a build takes about 0.2-3 s): the
        service's worker tells its pool, which then does not count the build
        against the plan's deadline.
    """

    def __init__(
        self,
        ipopt: dict[str, Any],
        max_shapes: int | None = None,
        on_build: Callable[[ProblemShape, bool, float | None], None] | None = None,
    ) -> None:
        self._ipopt = ipopt
        self.max_shapes = max(MIN_MAX_SHAPES, max_shapes or max_shapes_from_env())
        self.on_build = on_build
        self._problems: OrderedDict[Key, CompiledProblem] = OrderedDict()
        self._dropped_build_s = 0.0
        self.evictions = 0
        self._watch = codegen.LibraryWatch()
        self.adopted = 0
        """Problems swapped from the VM to a library compiled after they were built."""

    def adopt_compiled(self) -> int:
        """Swap in the libraries a background compile has cached since the problems were
        built (:meth:`CompiledProblem.adopt_library`); returns how many were."""
        swapped = sum(problem.adopt_library() for problem in self._problems.values())
        self.adopted += swapped
        return swapped

    def get(self, shape: ProblemShape, sweep: bool = False) -> CompiledProblem:
        if self._watch.changed():
            self.adopt_compiled()
        key = (shape, sweep)
        problem = self._problems.get(key)
        if problem is not None:
            self._problems.move_to_end(key)
            return problem
        if self.on_build is not None:
            self.on_build(shape, sweep, None)
        options = {**self._ipopt, **(SWEEP_IPOPT if sweep else {})}
        variants = SWEEP_VARIANTS if sweep else FULL_VARIANTS
        problem = CompiledProblem(shape, options, variants)
        extend_stop(problem.build_s)
        if self.on_build is not None:
            self.on_build(shape, sweep, problem.build_s)
        self._problems[key] = problem
        self._evict()
        return problem

    def _evict(self) -> None:
        if len(self._problems) <= self.max_shapes:
            return
        while len(self._problems) > self.max_shapes:
            _, dropped = self._problems.popitem(last=False)
            self._dropped_build_s += dropped.build_s
            self.evictions += 1
        # A plan in flight may still hold a dropped problem; it goes with the plan.
        del dropped
        gc.collect()
        _trim_heap()

    def requested(self, scenario: Scenario, heading_free: bool) -> CompiledProblem:
        """The problem on the scenario's own mesh."""
        return self.get(shape_for(scenario, scenario.nodes, heading_free))

    def sweep(self, scenario: Scenario) -> CompiledProblem:
        """The fixed-heading problem on the heading sweep's coarser mesh."""
        return self.get(shape_for(scenario, sweep_nodes(scenario.nodes), False), sweep=True)

    def search_solvers(self, scenario: Scenario) -> list[SolverKey]:
        """The (shape, sweep, variant) solvers a heading search of ``scenario`` uses: the
        sweep's warm continuation and the requested heading-free second opinion."""
        sweep = (shape_for(scenario, sweep_nodes(scenario.nodes), False), True, "warm")
        if scenario.ground_per_heading:  # a DEM, obstacles: basins refined at fixed headings
            return [sweep, (shape_for(scenario, scenario.nodes, False), False, None)]
        return [sweep, (shape_for(scenario, scenario.nodes, True), False, "opinion")]

    def prepare(self, solvers: list[SolverKey]) -> float:
        """Build these solvers now (their problems too); the seconds it took, which a search
        adds to its deadline.

        Built as the search went, a cold planner's first plan (a CLI's) would spend its
        deadline on them, sweep only some headings and miss the best one."""
        began = time.perf_counter()
        for shape, sweep, variant in solvers:
            problem = self.get(shape, sweep)
            if variant is None or problem.has_variant(variant):
                continue  # the cold solver is built with its problem
            # Announced as a problem's build is: a service moves its kill on for it too.
            if self.on_build is not None:
                self.on_build(shape, sweep, None)
            before = problem.build_s
            problem.variant(variant)
            if self.on_build is not None:
                self.on_build(shape, sweep, problem.build_s - before)
        return time.perf_counter() - began

    def for_nodes(self, nodes: Nodes) -> list[CompiledProblem]:
        """Every problem requests with these node counts use (built now if need be)."""
        return [self.get(shape, sweep) for shape, sweep in request_shapes(nodes)]

    def items(self) -> Iterator[tuple[Key, CompiledProblem]]:
        return iter(list(self._problems.items()))

    def __contains__(self, key: Key) -> bool:
        return key in self._problems

    def __len__(self) -> int:
        return len(self._problems)

    @property
    def build_s(self) -> float:
        """Seconds spent building problems so far, dropped ones included."""
        return self._dropped_build_s + sum(p.build_s for p in self._problems.values())
