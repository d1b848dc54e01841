"""The plan made of the search's attempts: the best accepted one verified, or why none is."""

from __future__ import annotations

import json
import logging
import time
from typing import Any

from planner.compiled.budget import OUT_OF_TIME, Budget, RiskCost, risk_skip_reason
from planner.compiled.flights import Flights
from planner.model.envelope import vehicle_envelope
from planner.model.feasibility import explain_failure
from planner.model.scenario import Scenario
from planner.report.footprint import planned_footprint
from planner.report.manoeuvre import Manoeuvre
from planner.report.obstacles import violation
from planner.report.result import PlanResult, SolverFigures
from planner.report.verify import verify
from planner.risk import assess_scenario
from planner.search.attempts import ACCEPTED, Attempt
from planner.search.heading import in_sector

logger = logging.getLogger(__name__)


def manoeuvre_in_sector(scenario: Scenario, attempt: Attempt) -> tuple[Manoeuvre, bool]:
    """The manoeuvre of ``attempt`` (an accepted solve) and whether its heading lies in the
    scenario's heading sector, within the 0.5 degrees of the solver's tolerance."""
    plan = Manoeuvre.from_solution(scenario, attempt.raw, attempt.heading_xy)
    sector = scenario.constraints.heading_sector_deg
    return plan, in_sector(plan.heading_deg, sector, slack_deg=0.5)


def plan_result(
    scenario: Scenario,
    attempts: list[Attempt],
    figures: SolverFigures,
    started: float,
    flights: Flights,
) -> PlanResult:
    """``optimal`` with the cheapest accepted attempt verified and its footprint;
    ``infeasible`` or ``solver_failed`` with a reason in words otherwise."""
    envelope = vehicle_envelope(scenario.vehicle, scenario.payload.mass_kg)
    good = [a for a in attempts if a.raw.return_status in ACCEPTED]
    result = PlanResult(
        status="solver_failed",
        request=scenario.to_request(),
        scenario=scenario,
        envelope=envelope,
        solver=figures,
    )
    if good:
        best = min(good, key=lambda a: a.raw.cost)
        plan, inside = manoeuvre_in_sector(scenario, best)
        figures.return_status = best.raw.return_status
        if not inside:
            result.reason = f"the best heading {plan.heading_deg:.1f} deg left the sector"
        else:
            result.status = "optimal"
            result.manoeuvre = plan
            result.raw = best.raw
            result.verification = verify(plan, flights)
            result.footprint = planned_footprint(plan)
            # Not optimal-and-silent: a re-flight inside an obstacle's margin says so.
            result.reason = violation(list(result.verification.obstacles))
    elif not attempts and figures.return_status == OUT_OF_TIME:
        result.reason = (
            "no heading was solved before the deadline: give a longer deadline_s "
            "(or fewer nodes); this says nothing about whether the drop can be flown"
        )
    elif not attempts:
        result.status = "infeasible"
        result.reason = "no allowed heading can be flown from this start in this wind"
    else:
        worst = min(attempts, key=lambda a: max(a.raw.violations.values()))
        figures.return_status = worst.raw.return_status
        result.status, result.reason = explain_failure(
            scenario, worst.raw.return_status, worst.raw.violations
        )
    figures.wall_ms = (time.perf_counter() - started) * 1e3
    return result


def plan_risk(result: PlanResult, budget: Budget, cost: RiskCost) -> None:
    """Set the risk figures the scenario asks for (``scenario.risk``) on ``result``, when
    they fit in ``budget``; otherwise, or when the Monte Carlo fails (logged), the plan's
    ``omitted`` says why there are none. After the solver's wall time: the plan's solver
    figures stay those of its solves (bench/)."""
    plan = result.manoeuvre
    samples = plan.scenario.risk.samples if plan is not None else 0
    if samples <= 0:
        return
    reason = risk_skip_reason(budget, cost, samples)
    if reason is not None:
        result.omitted.append({"part": "risk", "reason": reason})
        return
    started = time.perf_counter()
    try:
        risk = assess_scenario(result)
    except Exception as exc:
        logger.exception("the risk assessment of an optimal plan failed")
        result.omitted.append({"part": "risk", "reason": _failure_words(exc)})
        return
    if not _finite(risk):
        # Flights of this uncertainty diverged (an overflow in a sample): no figure from them.
        logger.warning("the Monte Carlo of an optimal plan gave non-finite figures")
        result.omitted.append({"part": "risk", "reason": DIVERGED})
        return
    result.risk = risk
    cost.observe(samples, time.perf_counter() - started)


DIVERGED = (
    "not assessed: some of the Monte Carlo's flights diverged under this uncertainty "
    "(non-finite figures); smaller uncertainty sigmas or a payload nearer the planned one "
    "would help; the plan itself is unchanged"
)


def _finite(value: Any) -> bool:
    """Whether every number in ``value`` (dicts, lists, floats, arrays) is finite.

    One pass of the C JSON encoder, which refuses nan and inf (``allow_nan`` False):
    the Python walk with ``np.isfinite`` per float it replaces took 10-12 ms of a default
    assessment's ~1000 numbers. Arrays and numpy numbers go in as lists and numbers
    (:func:`_as_plain`), anything else as null (no number to check).
    """
    try:
        json.dumps(value, allow_nan=False, default=_as_plain, skipkeys=True)
    except ValueError:
        return False
    return True


def _as_plain(value: Any) -> Any:
    """What the encoder checks of a value it cannot encode: an array's or numpy number's
    numbers (``tolist``), else nothing."""
    return value.tolist() if hasattr(value, "dtype") and hasattr(value, "tolist") else None


def _failure_words(exc: Exception) -> str:
    """A failed Monte Carlo in the plan's words: the exception's type only, as its text may
    carry the service's internals (the worker's log has the traceback)."""
    return (
        f"the Monte Carlo failed ({type(exc).__name__}); the plan itself is unchanged and "
        "the service's log has the details"
    )
