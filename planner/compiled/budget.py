"""What is left of a plan's wall time, and whether the work after the search fits in it.

A plan's ``max_wall_s`` (the service's ``deadline_s``) is for the whole plan: the
heading search, then the risk Monte Carlo, the conventional drop and its Monte
Carlo. A service kills a worker that overruns its deadline by more than its grace,
so the work after the search runs only when what is left fits it, and the plan says
what it left out and why (``PlanResult.omitted``, ``schemas.Omission``) instead.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass, field

RISK_S_PER_SAMPLE = 0.0006
"""The Monte Carlo's cost per sample before one is measured: about twice a quiet
machine's (bench/README.md, Risk), as a loaded machine is slower."""
RISK_FIXED_S = 0.02
"""And its cost whatever the samples (the tracker's gains, the figures)."""
OUT_OF_TIME = "not run: deadline passed"
"""``solver.return_status`` of a search that solved no heading before its deadline (and
its slack, :data:`planner.search.sweep.UNSOLVED_SLACK_S`) and stopped without trying more."""
MIN_SEARCH_S = 0.5
"""A heading search after the plan's own (the conventional drop, the failsafe's payload
bisection) starts only with this much left: one cut shorter finds no plan (a warm
default plan takes 0.1-0.5 s)."""


@dataclass
class Budget:
    """The end of a plan's wall time on ``clock`` (``time.perf_counter`` seconds)."""

    deadline: float
    clock: Callable[[], float] = time.perf_counter

    @classmethod
    def starting(
        cls, started: float, max_wall_s: float, clock: Callable[[], float] = time.perf_counter
    ) -> Budget:
        """The budget of a plan started at ``started`` with ``max_wall_s`` to run."""
        return cls(started + max_wall_s, clock)

    def left_s(self) -> float:
        """Seconds left before the deadline (0 once it has passed)."""
        return max(0.0, self.deadline - self.clock())

    def fits(self, seconds: float) -> bool:
        """Whether work of ``seconds`` finishes before the deadline."""
        return self.clock() + seconds <= self.deadline


RISK_RATE_SPAN = (0.5, 5.0)
"""The Monte Carlo's rate per sample is taken within these multiples of the reference
one: a first run that pays one-off costs, or a load spike, cannot make the next plan
skip its risk (500 samples at most 1.5 s), and a rate below half the reference machine's
is a clock's artefact."""
RECENT_RUNS = 5


@dataclass
class RiskCost:
    """The Monte Carlo's expected wall time, from the median rate of the last few measured
    in this process (the machine's load moves it 2-4x), within :data:`RISK_RATE_SPAN`."""

    per_sample_s: float = RISK_S_PER_SAMPLE
    recent: list[float] = field(default_factory=list)

    def estimate_s(self, samples: int) -> float:
        """Expected seconds of a Monte Carlo of ``samples``."""
        return RISK_FIXED_S + samples * self.per_sample_s

    def observe(self, samples: int, seconds: float) -> None:
        """Record one Monte Carlo of ``samples`` that took ``seconds``."""
        if samples <= 0:
            return
        self.recent = [*self.recent, max(0.0, seconds - RISK_FIXED_S) / samples][-RECENT_RUNS:]
        low, high = (RISK_S_PER_SAMPLE * k for k in RISK_RATE_SPAN)
        self.per_sample_s = min(max(float(statistics.median(self.recent)), low), high)


def risk_skip_reason(budget: Budget, cost: RiskCost, samples: int) -> str | None:
    """Why a Monte Carlo of ``samples`` is not run in ``budget``, or None when it fits."""
    needed = cost.estimate_s(samples)
    if budget.fits(needed):
        return None
    return (
        f"not assessed: {budget.left_s():.2f} s of the deadline was left and "
        f"{samples} samples take about {needed:.2f} s here; give a longer deadline_s "
        "or fewer risk.samples"
    )


def conventional_skip_reason(budget: Budget) -> str | None:
    """Why the conventional drop is not planned in ``budget``, or None when it is."""
    if budget.fits(MIN_SEARCH_S):
        return None
    return (
        f"not planned: {budget.left_s():.2f} s of the deadline was left and the "
        f"conventional drop needs at least {MIN_SEARCH_S:g} s; give a longer "
        "deadline_s or set conventional.enabled to false"
    )
