"""Shared planner fixtures: one compiled planner per test session."""

import pytest

from planner import Planner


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
