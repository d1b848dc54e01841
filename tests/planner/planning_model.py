"""A plan flown in its own planning model, for tests that re-fly a plan exactly."""

from dataclasses import replace

from planner.model.airframe import TruthModel
from planner.report.manoeuvre import Manoeuvre


def in_planning_model(plan: Manoeuvre) -> Manoeuvre:
    """``plan`` flown in its own planning model: the truth model with every part off (the
    plan's drag, instant thrust, eq. 6 as printed), so a re-flight repeats the plan."""
    scenario = plan.scenario
    planning = TruthModel.planning(scenario.vehicle)
    branch = plan.failsafe
    if branch is not None:
        branch = replace(branch, scenario=replace(branch.scenario, truth_model=planning))
    return replace(plan, scenario=replace(scenario, truth_model=planning), failsafe=branch)


PLANNING_TRUTH = {
    "drag": "vector",
    "motor_time_constant_s": 0.0,
    "authority_thrust_fraction": 0.0,
    "pitch_rate_limit": False,
}
"""A request's truth_model that is the default plan's own model (eq. 2's drag, every
other part off): its verification then checks the plan itself."""
PAPER_TRUTH = {**PLANNING_TRUTH, "drag": "per_axis"}
"""The same for a plan made with the paper's eq. 13."""
PAPER_VEHICLE = {"drag_model": "per_axis"}
"""The vehicle section of a plan in the paper's own planning model (eq. 13's drag)."""
