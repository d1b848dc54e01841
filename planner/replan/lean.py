"""A warm re-plan as a flight loop takes it: the solve and the new setpoints now, the rest
when asked.

A flight loop adopts a re-plan by its setpoints: the sampled trajectory (eqs. 6, 13 and
16 between the nodes, :mod:`planner.report.trajectory`), the stuck-payload branch's,
the heading and the release point. Everything else a plan carries (the re-flight in
the truth model and its footprint, the abort gate's pull-outs, the exposure, the
solution's lists, the check that every number is finite over the whole dict) costs
several times the solve and the loop never reads it; :meth:`LeanReplan.result` builds
the whole :class:`~planner.report.result.PlanResult` (``Planner.replan``'s answer)
from the same solve when asked, once.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

from planner.compiled.flights import Flights
from planner.model.scenario import Scenario
from planner.ocp.layout import RawSolution
from planner.outcome import manoeuvre_in_sector, plan_result
from planner.report.manoeuvre import Manoeuvre
from planner.report.result import PlanResult, SolverFigures, finite, release_dict, solver_dict
from planner.report.trajectory import DEFAULT_DT_S, sample
from planner.search.attempts import ACCEPTED, Attempt

FLIGHT_KEYS = (
    "replanned_from",
    "status",
    "dt_s",
    "heading_deg",
    "release",
    "trajectory",
    "failsafe_trajectory",
)
"""The keys of :meth:`LeanReplan.flight_dict`: what the executor's loop reads of a plan
(``flight.mavlink.reference.PlanReference``, ``flight.executor.release.aim_along``)."""


@dataclass
class LeanReplan:
    """One warm re-plan's solve, with its manoeuvre when it is a plan (``None`` if not)."""

    scenario: Scenario
    attempt: Attempt
    figures: SolverFigures
    started: float
    flights: Flights
    replanned_from: str | None = None
    manoeuvre: Manoeuvre | None = None
    _full: PlanResult | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        raw = self.attempt.raw
        if raw.return_status in ACCEPTED:
            # As plan_result: its manoeuvre, and optimal when in the (re-plan: no) sector.
            plan, inside = manoeuvre_in_sector(self.scenario, self.attempt)
            if inside:
                self.manoeuvre = plan
                self.figures.return_status = raw.return_status
        self.figures.wall_ms = (time.perf_counter() - self.started) * 1e3

    @property
    def raw(self) -> RawSolution | None:
        """The solution when it is a plan (as ``PlanResult.raw``)."""
        return self.attempt.raw if self.manoeuvre is not None else None

    @property
    def status(self) -> str:
        """``optimal`` for a plan (no re-flight needed); otherwise the full result's."""
        return "optimal" if self.manoeuvre is not None else self.result().status

    @property
    def reason(self) -> str | None:
        """The full result's reason. For a plan it is none but the obstacles' (the
        re-flight's clearance to them): only a plan among obstacles builds the result."""
        if self.manoeuvre is not None and self.scenario.airspace is None:
            return None
        return self.result().reason

    def result(self) -> PlanResult:
        """The whole plan of this solve, as ``Planner.replan`` gives it (without risk),
        built on the first call: the re-flight, the footprint, the reason."""
        if self._full is None:
            attempts, figures = [self.attempt], self.figures
            full = plan_result(self.scenario, attempts, figures, self.started, self.flights)
            full.replanned_from = self.replanned_from
            self._full = full
        return self._full

    def flight_dict(self, dt_s: float = DEFAULT_DT_S) -> dict[str, Any]:
        """The keys :data:`FLIGHT_KEYS` of ``result().to_dict(dt_s)``, the same numbers,
        computed without the rest; ``solver`` as the plan's (its wall time until now)."""
        plan = self.manoeuvre
        if plan is None:
            full = self.result().to_dict(dt_s)
            return {key: full[key] for key in (*FLIGHT_KEYS, "solver")}
        # The samples are finite plain floats already (sample checks its arrays): the walk
        # of finite() is for the rest, a tenth of the numbers.
        out = finite(
            {
                "replanned_from": self.replanned_from,
                "status": "optimal",
                "dt_s": dt_s,
                "heading_deg": plan.heading_deg,
                "release": release_dict(plan, self.scenario),
                "trajectory": None,
                "failsafe_trajectory": None,
                "solver": solver_dict(self.figures),
            }
        )
        out["trajectory"] = sample(plan, dt_s)
        if plan.failsafe is not None:
            out["failsafe_trajectory"] = sample(plan.failsafe, dt_s)
        return out
