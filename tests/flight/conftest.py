"""The flight tests' shared plans: one planner, the paper's drop and its stuck-payload variant,
planned once per session (each a few seconds); and a re-planning worker warmed once."""

from __future__ import annotations

from typing import Any

import pytest

PAPER_REQUEST: dict[str, Any] = {
    "payload": {"mass_kg": 0.85},
    "target": {"lat_deg": 47.0, "lon_deg": 8.0},
    # Nothing flown reads the Monte Carlo or the conventional drop (the executor flies the
    # trajectory, its stages and limits): the same trajectory, 0.09 s of CPU instead of 1.4.
    "risk": {"samples": 0},
    "conventional": {"enabled": False},
}


@pytest.fixture(scope="session")
def planner():
    from planner import Planner

    instance = Planner()
    yield instance
    instance.close()


def _plan(planner: Any, request: dict[str, Any]) -> dict[str, Any]:
    from flight.finish import finish

    result = planner.plan(request, max_wall_s=60.0)
    assert result.status == "optimal", result.reason
    return finish(result.to_dict())


@pytest.fixture(scope="session")
def paper_plan(planner) -> dict[str, Any]:
    """The paper's drop (0.85 kg, 40 m out at 25 m) with a WGS84 target."""
    return _plan(planner, PAPER_REQUEST)


@pytest.fixture(scope="session")
def stuck_plan(planner) -> dict[str, Any]:
    """The same drop with the stuck-payload branch (``safety.failsafe``)."""
    return _plan(planner, {**PAPER_REQUEST, "safety": {"failsafe": "stuck_payload"}})
