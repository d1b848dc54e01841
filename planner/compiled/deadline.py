"""A hard stop on the clock for every IPOPT solve of a plan or re-plan.

IPOPT's own ``max_wall_time`` bounds one solve (2 s), not the plan's deadline: on a
loaded machine a plan's last solves could run past the service's kill at the deadline
plus its grace. Each solver carries a
:class:`StopAtDeadline` iteration callback that asks IPOPT to stop (status
:data:`STOPPED_AT_DEADLINE`) once the clock passes the stop set by
:func:`solving_until`, looking at the first iteration and every :data:`CHECK_EVERY`-th
after it; outside that context nothing stops.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Iterator, Sequence

import casadi as ca

from planner.model.feasibility import STOPPED_AT_DEADLINE

__all__ = [
    "CHECK_EVERY",
    "STOPPED_AT_DEADLINE",
    "StopAtDeadline",
    "current_stop",
    "extend_stop",
    "past_stop",
    "solving_until",
]

CHECK_EVERY = 5
"""IPOPT iterations between two looks at the clock (``iteration_callback_step``): a call
into Python costs about 45 us, 3 % of a warm re-plan's 3-4 iterations when made at every
one; five iterations late is a few milliseconds quiet, a tenth of a second loaded."""

_stop_at = math.inf
"""perf_counter() past which every solve stops; one planner per process, one thread."""


@contextlib.contextmanager
def solving_until(stop_at: float) -> Iterator[None]:
    """Every solve inside stops at ``stop_at`` (perf_counter seconds); nested stops keep
    the earlier one, and the previous stop comes back on exit."""
    global _stop_at
    before = _stop_at
    _stop_at = min(before, stop_at)
    try:
        yield
    finally:
        _stop_at = before


def extend_stop(seconds: float) -> None:
    """Move the stop on by ``seconds``: building a problem's solvers (seconds, once per
    shape) is not solving, as the service's kill moves on for builds too."""
    global _stop_at
    _stop_at += seconds


def current_stop() -> float:
    """The stop now in force (``math.inf`` outside :func:`solving_until`), to hand on to
    the helper process: perf_counter is the system's monotonic clock, shared by both."""
    return _stop_at


def past_stop() -> bool:
    """Whether the clock has passed the stop of the solves now running."""
    return time.perf_counter() > _stop_at


class StopAtDeadline(ca.Callback):
    """An ``nlpsol`` iteration callback that returns 1 (stop) past :func:`solving_until`'s
    stop; its inputs are the solver's outputs, sized like the NLP's."""

    def __init__(self, name: str, n_x: int, n_g: int, n_p: int) -> None:
        ca.Callback.__init__(self)
        self._sizes = {"x": n_x, "lam_x": n_x, "g": n_g, "lam_g": n_g, "lam_p": n_p, "f": 1}
        self.construct(name, {})

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "stop"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self._sizes[ca.nlpsol_out(i)], 1)

    def eval(self, arg: Sequence[ca.DM]) -> list[int]:
        return [1 if past_stop() else 0]
