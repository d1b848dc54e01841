"""Where one warm re-plan's time goes, part by part: the executor's path before issue 39
(``Planner.replan`` and the plan's ``to_dict``) and the lean one (``replan_lean`` and its
``flight_dict``), from the same plans and states (:mod:`bench.replan.bench_replan`'s cases).

Each part is timed by a wrapper around the function that does it (a call inside a
part of the same name counts once); "the rest" is the re-plan's wall time less the
parts. The wrappers cost about a microsecond a call.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np

import planner.outcome
import planner.planner
import planner.replan.lean
import planner.report.result
from planner.compiled.solvers import CompiledProblem
from planner.replan.previous import Previous
from planner.report.manoeuvre import Manoeuvre
from planner.report.result import PlanResult

PARTS = (
    ("previous plan (Previous.of_result)", "previous"),
    ("NLP solve (IPOPT)", "solve"),
    ("guess and multipliers (resolve less the solve)", "resolve"),
    ("manoeuvre of the solution", "manoeuvre"),
    ("re-flight in the truth model (verify)", "verify"),
    ("footprint", "footprint"),
    ("dense trajectory sampled at dt (eqs. 6, 13)", "sample"),
    ("abort gate's pull-outs", "abort_gate"),
    ("exposure", "exposure"),
    ("solution's lists", "solution"),
    ("finite-number walk of the dict", "finite"),
)


class Clock:
    """Seconds per part of the re-plan being timed."""

    def __init__(self) -> None:
        self.spent: dict[str, float] = {}
        self._inside: set[str] = set()

    def timed(self, part: str, function: Callable) -> Callable:
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            if part in self._inside:  # a recursive call (the finite walk) counts once
                return function(*args, **kwargs)
            self._inside.add(part)
            started = time.perf_counter()
            try:
                return function(*args, **kwargs)
            finally:
                self.spent[part] = self.spent.get(part, 0.0) + time.perf_counter() - started
                self._inside.discard(part)

        return wrapper


def _targets() -> list[tuple[Any, str, str, bool]]:
    """(owner, attribute, part, a classmethod) of every function timed."""
    result, lean = planner.report.result, planner.replan.lean
    return [
        (Previous, "of_result", "previous", True),
        (CompiledProblem, "solve", "solve", False),
        (planner.planner, "resolve", "resolve", False),
        (Manoeuvre, "from_solution", "manoeuvre", True),
        (planner.outcome, "verify", "verify", False),
        (planner.outcome, "planned_footprint", "footprint", False),
        (result, "sample", "sample", False),
        (lean, "sample", "sample", False),
        (result, "abort_gate_dict", "abort_gate", False),
        (PlanResult, "_exposure_dict", "exposure", False),
        (result, "_solution_dict", "solution", False),
        (result, "finite", "finite", False),
        (lean, "finite", "finite", False),
    ]


@contextmanager
def clocked(clock: Clock) -> Iterator[None]:
    """Every function of :func:`_targets` timed on ``clock`` while inside."""
    saved = []
    for owner, name, part, is_classmethod in _targets():
        original = owner.__dict__[name]
        saved.append((owner, name, original))
        if is_classmethod:
            setattr(owner, name, classmethod(clock.timed(part, original.__func__)))
        else:
            setattr(owner, name, clock.timed(part, original))
    try:
        yield
    finally:
        for owner, name, original in saved:
            setattr(owner, name, original)


def split(planner_: Any, all_cases: list, repeats: int) -> dict[str, dict[str, list[float]]]:
    """Per path, per part: ms of each re-plan (``total`` and ``rest`` included)."""
    out: dict[str, dict[str, list[float]]] = {"executor": {}, "lean": {}}
    for case in all_cases:
        request = {"state": case.state, "wind": case.wind}
        for _ in range(repeats):
            for path in ("executor", "lean"):
                clock = Clock()
                with clocked(clock):
                    started = time.perf_counter()
                    if path == "lean":
                        planner_.replan_lean(case.result, request).flight_dict()
                    else:
                        planner_.replan(case.result, request).to_dict()
                    total = time.perf_counter() - started
                # The solve runs inside resolve: resolve's own part is the rest of it.
                clock.spent["resolve"] = clock.spent.get("resolve", 0.0) - clock.spent["solve"]
                parts = out[path]
                for _, part in PARTS:
                    parts.setdefault(part, []).append(clock.spent.get(part, 0.0) * 1e3)
                parts.setdefault("total", []).append(total * 1e3)
                parts.setdefault("rest", []).append((total - sum(clock.spent.values())) * 1e3)
    return out


def print_split(planner_: Any, all_cases: list, repeats: int) -> None:
    """The table of :func:`split`: the median ms per re-plan of each part, per path."""
    figures = split(planner_, all_cases, repeats)
    n = len(figures["lean"]["total"])
    print(f"\nwhere a warm re-plan's time goes ({n} re-plans per path, median ms per re-plan)")
    print("| part | executor before (replan + to_dict) | lean (replan_lean + flight_dict) |")
    print("|---|---:|---:|")
    for label, part in (*PARTS, ("the rest", "rest"), ("**total**", "total")):
        cells = [float(np.median(figures[path][part])) for path in ("executor", "lean")]
        print(f"| {label} | {cells[0]:.2f} | {cells[1]:.2f} |")
