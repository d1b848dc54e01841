"""Fixtures of the viewer's tests: hand-made plans (see made_up_plans.py)."""

import pytest
from made_up_plans import make_plan

import schemas


@pytest.fixture
def plan() -> schemas.Plan:
    return make_plan()


@pytest.fixture
def pump_plan() -> schemas.Plan:
    return make_plan(release_model="pump", heading_deg=200.0, plan_id="p-test-pump")
