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
