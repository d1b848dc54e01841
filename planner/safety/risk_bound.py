"""Risk-bounded plans: constraint back-off until the closed loop meets a ground-contact bound.

The nominal plan spends every margin (eq. 18's clearance at exactly h_min, the
usable thrust in full), so the first error eats into the clearance. Given a
bound p on the probability of touching the terrain, the planner tightens its
own constraints by constraint back-off from sample quantiles, iterated:

1. plan with the clearance h_min + b and a thrust reserve r (the plan may use
   (1 - r) of the usable thrust; the tracker keeps all of it);
2. fly the plan closed loop under the uncertainty model (planner.risk) and take
   the Wilson upper bound, at the requested confidence, of the share of
   flights that touch the terrain;
3. stop when that bound is at most p; else raise b by the shortfall of the
   flights' p-quantile of the minimum clearance below zero plus a step, and r
   by a step, and go again.

Each round is one plan and one Monte Carlo; the back-off only grows, so the
rounds end in success, at the round limit, at the deadline or when no plan
exists any more. The rounds are reported (``PlanResult.safety``) so a crew sees
what the margin cost.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from statistics import NormalDist
from typing import Any

import numpy as np

from planner.model.errors import ScenarioError
from planner.model.scenario import Scenario
from planner.report.result import PlanResult
from planner.risk.figures import wilson_interval
from planner.risk.montecarlo import monte_carlo
from planner.risk.uncertainty import Uncertainty

MAX_ROUNDS = 6
CLEARANCE_STEP_M = 0.5
"""Added to the quantile's shortfall each round, so a round that only just misses moves."""
RESERVE_STEP = 0.03
MAX_RESERVE = 0.15
"""The plan keeps at least 85 % of the usable thrust: a larger reserve gives up the dive."""
MAX_SAMPLES = 5000
ROUND_S = 2.5
"""A round's plan and Monte Carlo take about this long here (sized for the deadline check)."""


@dataclass(frozen=True)
class Backoff:
    """The tightening of one round: clearance back-off b (m) and thrust reserve r (share)."""

    clearance_m: float = 0.0
    thrust_reserve: float = 0.0

    def applied(self, scenario: Scenario) -> Scenario:
        """The scenario the plan of this round solves (h_min + b, (1 - r) of the thrust)."""
        c, v = scenario.constraints, scenario.vehicle
        return replace(
            scenario,
            constraints=replace(c, min_clearance_m=c.min_clearance_m + self.clearance_m),
            vehicle=replace(
                v, usable_thrust_fraction=v.usable_thrust_fraction * (1.0 - self.thrust_reserve)
            ),
        )


def samples_for(bound: float, confidence: float) -> int:
    """Flights enough that none touching proves the bound: z^2 (1 - p) / p, with 30 % more."""
    z = NormalDist().inv_cdf(confidence)
    # Capped before rounding: a bound of 1e-308 asks for more flights than a float holds.
    wanted = min(float(MAX_SAMPLES), 1.3 * z * z * (1.0 - bound) / bound)
    return max(200, math.ceil(wanted))


def upper_bound(events: int, trials: int, confidence: float) -> float:
    """The one-sided Wilson upper bound of a share at ``confidence``."""
    z = NormalDist().inv_cdf(confidence)
    return wilson_interval(events, trials, z)[1]


def risk_bounded(
    scenario: Scenario,
    plan: Callable[[Scenario], PlanResult],
    deadline: float,
) -> PlanResult:
    """The cheapest plan found whose closed-loop ground-contact probability is at most
    ``scenario.safety.max_ground_contact_probability`` (at ``safety.confidence``), or an
    ``infeasible`` answer with the best risk reached and what would help.

    ``plan`` plans one (backed-off) scenario without its risk figures.
    """
    safety = scenario.safety
    bound, confidence = safety.max_ground_contact_probability, safety.confidence
    assert bound is not None, "risk_bounded needs a bound"
    samples = samples_for(bound, confidence)
    uncertainty = Uncertainty.from_dict(scenario.uncertainty)
    backoff, rounds = Backoff(), []
    best: tuple[float, PlanResult] | None = None
    target = Target(bound, confidence, samples)
    result = plan(scenario)
    if result.status != "optimal" or result.manoeuvre is None:
        # No plan as asked: the bound is not what refused it, and its reason stays.
        result.safety = _report(target, False, [], None)
        return result
    stopped = None
    for index in range(MAX_ROUNDS):
        if index:
            try:
                result = plan(backoff.applied(scenario))
            except ScenarioError as exc:
                # The back-off, not the request, made the scenario unflyable.
                stopped = _refused_round(index, backoff, exc)
                break
        if result.status != "optimal" or result.manoeuvre is None:
            stopped = f"round {index + 1}'s plan found none ({result.reason})"
            break
        # Flown as the real vehicle: the true clearance limit and the tracker's full thrust.
        flown = result.manoeuvre.with_scenario(scenario)
        outcomes = monte_carlo(flown, uncertainty, samples, scenario.risk.seed + index)
        clearance = outcomes.closed_loop.min_clearance
        contacts = int((clearance < 0.0).sum())
        upper = upper_bound(contacts, samples, confidence)
        survives = branch_survives(scenario, result)
        rounds.append(_round(backoff, result, contacts, samples, upper, survives))
        if survives is not False and (best is None or upper < best[0]):
            best = (upper, result)
        if (upper <= bound and survives is not False) or time.perf_counter() + ROUND_S > deadline:
            break
        shortfall = max(0.0, -float(np.quantile(clearance, bound)))
        backoff = Backoff(
            backoff.clearance_m + shortfall + CLEARANCE_STEP_M,
            min(MAX_RESERVE, backoff.thrust_reserve + RESERVE_STEP),
        )
    return _answer(scenario, result, best, rounds, target, stopped)


def _refused_round(index: int, backoff: Backoff, exc: ScenarioError) -> str:
    """Why round ``index`` (from 0) was not planned, in words: its own tightening made the
    scenario unflyable (a thrust reserve the vehicle cannot spare in this wind, say)."""
    # The refusal's own advice (after its ";") is for the request, which flew: left out.
    what = exc.message.split("; ")[0]
    return (
        f"round {index + 1} was not planned: its clearance back-off of "
        f"{backoff.clearance_m:.1f} m and thrust reserve of {backoff.thrust_reserve:.0%} "
        f"leave no flyable scenario ({what})"
    )


@dataclass(frozen=True)
class Target:
    """What the rounds aim at: the bound p at its confidence, with so many flights a round."""

    bound: float
    confidence: float
    samples: int


def branch_survives(scenario: Scenario, result: PlanResult) -> bool | None:
    """With both guards (``safety.failsafe = "stuck_payload"`` too): whether the round's
    stuck-payload branch, re-flown in the truth model, keeps off the terrain; None without
    the failsafe. The re-flight levels off on the round's reduced thrust: if the branch
    survives that, it survives the vehicle's whole usable thrust."""
    if not scenario.safety.stuck_payload:
        return None
    return result.verification is not None and not result.verification.failure_hits_terrain


def _round(
    backoff: Backoff,
    result: PlanResult,
    contacts: int,
    samples: int,
    upper: float,
    survives: bool | None,
) -> dict[str, Any]:
    """One round's record: the tightening, the plan's cost and the risk it reached."""
    manoeuvre = result.manoeuvre
    assert manoeuvre is not None
    return {
        "clearance_backoff_m": backoff.clearance_m,
        "thrust_reserve": backoff.thrust_reserve,
        "cost": manoeuvre.cost,
        "ground_contacts": contacts,
        "samples": samples,
        "ground_contact_upper": upper,
        "stuck_payload_survives": survives,
    }


def _report(
    target: Target, met: bool, rounds: list[dict[str, Any]], reached: float | None
) -> dict[str, Any]:
    """The plan's ``safety`` (``schemas.SafetyReport``): the bound, the rounds, the best."""
    return {
        "max_ground_contact_probability": target.bound,
        "confidence": target.confidence,
        "samples": target.samples,
        "met": met,
        "rounds": rounds,
        "reached": reached,
    }


def _answer(
    scenario: Scenario,
    last: PlanResult,
    best: tuple[float, PlanResult] | None,
    rounds: list[dict[str, Any]],
    target: Target,
    stopped: str | None,
) -> PlanResult:
    """The plan that met the bound, or the last answer turned ``infeasible`` with why:
    the risk bound, named, what it reached, why the rounds stopped and what would help."""
    bound = target.bound
    met = best is not None and best[0] <= bound
    chosen = best[1] if best is not None and met else last
    chosen.safety = _report(target, met, rounds, None if best is None else best[0])
    if met:
        return chosen
    chosen.status = "infeasible"
    chosen.manoeuvre = chosen.verification = chosen.footprint = chosen.raw = None
    chosen.risk = None
    chosen.reason = _missed(scenario, best, rounds, target, stopped)
    return chosen


def _missed(
    scenario: Scenario,
    best: tuple[float, PlanResult] | None,
    rounds: list[dict[str, Any]],
    target: Target,
    stopped: str | None,
) -> str:
    """Why no round met the guards, the risk bound named, the best reached, why the rounds
    stopped and what would help, in words."""
    both = scenario.safety.stuck_payload
    if not rounds:
        what = "no plan"
    else:
        lowest = min(r["ground_contact_upper"] for r in rounds)
        what = f"at best {lowest:.2g} (upper bound)"
        if both and not any(r["stuck_payload_survives"] for r in rounds):
            what += ", and no round's stuck-payload branch kept off the terrain"
        elif both and best is not None:
            what = f"at best {best[0]:.2g} (upper bound) with a branch that survives"
    guards = " and survives a stuck payload" if both else ""
    larger = "A larger bound" if best is None else f"A bound of {best[0]:.2g} or more"
    why = "" if stopped is None else f"; {stopped}"
    return (
        f"the risk bound (safety.max_ground_contact_probability = {target.bound:g} at "
        f"{target.confidence:.0%} confidence) cannot be met: no plan keeps the ground-contact "
        f"probability at or below it{guards}, {what} after {len(rounds)} round(s) of "
        f"clearance back-off and thrust reserve{why}. {larger}, a lighter payload, a higher "
        "start, a lower minimum clearance or a longer deadline_s would help; without the "
        "bound the drop plans"
    )
