"""The dense trajectory (planner.report.trajectory): its drag computed once per step gives
the model's own derivatives (planner.model.dynamics, each drag its own call), to the bit."""

import numpy as np
import pytest

from planner.model.dynamics import state_derivative
from planner.report.trajectory import SUBSTEPS, dense

NODES = {"approach": 12, "release": 4, "recovery": 12}
WIND = {"speed_mps": 3.0, "from_bearing_deg": 135.0}
POWER = {"model": "power_law", "reference_height_m": 10.0, "exponent": 0.14}
REQUESTS = {
    "vector drag": {},
    "per-axis drag, a wind profile": {
        "vehicle": {"drag_model": "per_axis"},
        "environment": {"wind": {**WIND, "profile": POWER}},
    },
    "vector drag, a wind profile, the bucket": {
        "payload": {"mass_kg": 0.85, "release": {"model": "bucket"}},
        "environment": {"wind": {**WIND, "profile": POWER}},
    },
}


@pytest.mark.parametrize("name", list(REQUESTS))
def test_the_dense_derivatives_are_the_models_at_every_substep(planner, name):
    request = {
        "payload": {"mass_kg": 0.85},
        "environment": {"wind": WIND},
        "constraints": {"heading_deg": 20.0},
        "nodes": NODES,
        "risk": {"samples": 0},
        **REQUESTS[name],
    }
    plan = planner.plan(request).manoeuvre
    assert plan is not None
    d, v = dense(plan), plan.scenario.vehicle
    theta_ref, share = plan.controls[:, 0], plan.controls[:, 1]
    for j in range(SUBSTEPS + 1):
        x, m = d.states[:, j], d.mass[:, j]
        air = plan.air_at(x[:, 0], x[:, 2])
        thrust = share * plan.in_plane_limit(x)  # the crosswind drag of its own call
        model = state_derivative(
            list(x.T),
            theta_ref,
            thrust,
            m,
            v.drag_k_kg_per_m,
            v.pitch_gain_per_s,
            air.wind_along,
            air.wind_vertical,
            np,
            air.wind_across,
            plan.drag_vector,
        )
        expected = np.column_stack([np.broadcast_to(c, (plan.intervals,)) for c in model])
        assert np.array_equal(d.derivatives[:, j], expected), j
