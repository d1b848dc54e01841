"""Shared planner fixtures: one compiled planner per test session, the paper's plan."""

import pytest
from planning_model import in_planning_model

from planner import Planner
from planner.report.manoeuvre import Manoeuvre

PAPER_REQUEST = {"payload": {"mass_kg": 0.85}, "constraints": {"heading_deg": 0.0}}


@pytest.fixture(scope="session")
def planner() -> Planner:
    return Planner()


@pytest.fixture(scope="session")
def sweep_planner() -> Planner:
    """A planner without the library of solved dives: the heading sweep's own tests."""
    return Planner(library=False)


def request(**sections) -> dict:
    """A plan request with the paper's defaults and the given sections replaced."""
    base = {"payload": {"mass_kg": 0.85}}
    base.update(sections)
    return base


@pytest.fixture(scope="session")
def paper_result(planner: Planner):
    """The paper's experiment planned once per session (the Monte Carlo tests' plan)."""
    result = planner.plan(PAPER_REQUEST)
    assert result.status == "optimal", result.reason
    return result


@pytest.fixture(scope="session")
def paper_plan(paper_result) -> Manoeuvre:
    return paper_result.manoeuvre


@pytest.fixture(scope="session")
def paper_planning_plan(paper_plan) -> Manoeuvre:
    """The paper's plan flown in its planning model."""
    return in_planning_model(paper_plan)
