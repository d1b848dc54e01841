"""The compiled dense trajectory (planner.report.dense_kernel) against the numpy reference
(trajectory.dense_reference): the same numbers, to the bit, on plans of every release
model, both drag models and the stuck-payload branch, moved about by hypothesis (states,
controls, node times, wind, thrust); a wind profile stays on the reference."""

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.report.trajectory import dense, dense_reference, kernel_rate, sample

NODES = {"approach": 10, "release": 4, "recovery": 10}
WIND = {"speed_mps": 3.0, "from_bearing_deg": 135.0}
POWER = {"model": "power_law", "reference_height_m": 10.0, "exponent": 0.14}
PAYLOAD = {"mass_kg": 0.85}
REQUESTS = {
    "immediate, vector drag": {},
    "immediate, per-axis drag": {"vehicle": {"drag_model": "per_axis"}},
    "pump": {"payload": {**PAYLOAD, "release": {"model": "pump", "flow_kg_per_s": 2.0}}},
    "bucket, per-axis drag": {
        "payload": {**PAYLOAD, "release": {"model": "bucket"}},
        "vehicle": {"drag_model": "per_axis"},
    },
    "bucket, vector drag": {"payload": {**PAYLOAD, "release": {"model": "bucket"}}},
    "stuck-payload branch": {"safety": {"failsafe": "stuck_payload"}},
}
FIELDS = ("times", "states", "derivatives", "mass")


def solved(planner, sections):
    request = {
        "payload": PAYLOAD,
        "environment": {"wind": WIND},
        "constraints": {"heading_deg": 20.0},
        "nodes": NODES,
        "risk": {"samples": 0},
        **sections,
    }
    plan = planner.plan(request).manoeuvre
    assert plan is not None
    return plan


@pytest.fixture(scope="module")
def plans(planner):
    found = {name: solved(planner, sections) for name, sections in REQUESTS.items()}
    found["stuck-payload branch, its branch"] = found["stuck-payload branch"].failsafe
    return found


def same(plan) -> None:
    compiled, reference = dense(plan), dense_reference(plan)
    for field in FIELDS:
        a, b = getattr(compiled, field), getattr(reference, field)
        assert a.shape == b.shape, field
        # Bit for bit, nan where the reference's nan: libm's sin and cos are numpy's here.
        assert np.array_equal(a, b, equal_nan=True), (field, np.nanmax(np.abs(a - b)))


def moved(plan, seed: int, spread: float, wind: tuple, stretch: float, thrust: float):
    """``plan`` with its states, controls and node times moved (``spread`` of the noise),
    another uniform wind and thrust: inputs the solver would not give, same arithmetic."""
    rng = np.random.default_rng(seed)
    states = plan.states + spread * rng.normal(size=plan.states.shape) * [1, 3, 1, 3, 0.3]
    controls = plan.controls + spread * rng.normal(size=plan.controls.shape) * [0.3, 0.2]
    along, across, vertical = wind
    air = replace(plan.plane, wind_along=along, wind_across=across, wind_vertical=vertical)
    return replace(
        plan,
        states=states,
        controls=controls,
        node_times=plan.node_times * stretch,
        plane=air,
        thrust_limit=plan.thrust_limit * thrust,
        usable_thrust=plan.usable_thrust * thrust,
    )


@pytest.mark.parametrize("name", [*REQUESTS, "stuck-payload branch, its branch"])
def test_the_kernel_covers_the_plan_and_gives_the_references_numbers(plans, name):
    plan = plans[name]
    assert plan is not None
    assert kernel_rate(plan) is not None  # else the comparison would be the reference's own
    same(plan)


@settings(max_examples=30, deadline=None)
@given(
    name=st.sampled_from([*REQUESTS, "stuck-payload branch, its branch"]),
    seed=st.integers(0, 2**32 - 1),
    spread=st.floats(0.0, 2.0),
    wind=st.tuples(*[st.floats(-12.0, 12.0)] * 3),
    stretch=st.floats(0.5, 2.0),
    thrust=st.floats(0.3, 1.5),
)
def test_moved_plans_give_the_references_numbers(plans, name, seed, spread, wind, stretch, thrust):
    same(moved(plans[name], seed, spread, wind, stretch, thrust))


def test_a_wind_profile_stays_on_the_reference(planner):
    plan = solved(planner, {"environment": {"wind": {**WIND, "profile": POWER}}})
    assert kernel_rate(plan) is None
    same(plan)  # dense() is the reference there


def test_the_samples_follow_the_dense_solution(plans):
    """sample() reads the compiled dense solution: its last sample is the kernel's state
    at t_f, the plan's last node to the integration's error (eq. 16's defect)."""
    plan = plans["immediate, vector drag"]
    last = sample(plan)[-1]
    end = dense(plan).states[-1, -1]
    e, n = plan.heading_xy
    assert last["t_s"] == pytest.approx(plan.final_time)
    assert last["position_m"] == pytest.approx([end[0] * e, end[0] * n, end[2]], abs=1e-9)
    assert end == pytest.approx(plan.states[-1], abs=1e-3)


def test_the_warm_up_compiles_the_signature_every_plan_uses(plans):
    from planner.report import dense_kernel

    assert dense_kernel.warm_up() < 60.0
    for plan in plans.values():
        dense(plan)
    # One compiled version: the warm-up's types are the plans' (no compile on a plan).
    assert len(dense_kernel.integrate.signatures) == 1
