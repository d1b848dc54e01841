"""The conventional drop of the paper's introduction, planned for the same scenario.

A conventional planner keeps the vehicle inside its safe envelope with the
payload aboard: a pitch at which the thrust still holds the weight, at most
theta_nd of eq. 3, and a speed at most v_nd of eq. 4 (the level speed at that
pitch), and releases on the ballistic condition G. firedrop plans it as the
same OCP (eq. 15 with the request's weights, eqs. 16-18) with the envelope's
bounds added (``ProblemShape.envelope``, :meth:`planner.ocp.problem.DropProblem.envelope_rows`),
by the same heading search under the scenario's own heading rules. The envelope
is the loaded one at every node: a conventional planner treats the payload as
fixed and does not count on the lighter vehicle after the release.

The comparison is of the drop itself, so the conventional plan carries no
stuck-payload branch and no risk bound (inside the envelope the loaded vehicle
holds its weight at every node); a keep-out the request asks for applies to it
too, and its risk is assessed with the request's risk settings.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

from planner.model.envelope import vehicle_envelope
from planner.model.scenario import ConventionalSettings, Safety, Scenario
from planner.report.result import PlanResult, SolverFigures


def conventional_scenario(scenario: Scenario) -> Scenario:
    """The scenario of the conventional drop: inside the envelope, no failsafe, no bound,
    and no conventional drop of its own."""
    return replace(
        scenario,
        within_envelope=True,
        safety=Safety(),
        conventional=ConventionalSettings(enabled=False, trajectory=False),
        # Its plain Monte Carlo as the request asks; the re-planning one is the plan's own.
        risk=replace(scenario.risk, replan_hz=0.0),
    )


def envelope_refusal(scenario: Scenario) -> str | None:
    """Why no conventional drop can start from this scenario, or None (eqs. 3-4)."""
    loaded = vehicle_envelope(scenario.vehicle, scenario.payload.mass_kg).loaded
    if loaded.v_nd_mps is None:
        return (
            f"the usable thrust cannot hold the loaded weight (T/W {loaded.thrust_to_weight:.2f}): "
            "there is no safe envelope (eq. 3)"
        )
    if scenario.start.speed_mps > loaded.v_nd_mps:
        return (
            f"the start speed {scenario.start.speed_mps:.1f} m/s is above v_nd "
            f"{loaded.v_nd_mps:.1f} m/s (eq. 4): the conventional drop cannot start there"
        )
    return None


def plan_conventional(
    scenario: Scenario, plan_once: Callable[[Scenario], PlanResult]
) -> PlanResult:
    """The conventional drop of ``scenario``, planned by ``plan_once`` (the planner's own
    plan of a scenario); not optimal with the reason in words when there is none."""
    conventional = conventional_scenario(scenario)
    refusal = envelope_refusal(conventional)
    if refusal is not None:
        return PlanResult(
            status="infeasible",
            request=conventional.to_request(),
            scenario=conventional,
            envelope=vehicle_envelope(scenario.vehicle, scenario.payload.mass_kg),
            solver=SolverFigures(),
            reason=refusal,
        )
    result = plan_once(conventional)
    if result.status != "optimal":
        result.reason = (
            f"no drop inside the safe envelope (speed <= v_nd, pitch <= theta_nd, eqs. 3-4) "
            f"reaches the target from this start: {result.reason}"
        )
    return result
