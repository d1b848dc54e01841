"""The abort gate (planner/report/abort_gate.py): the last approach node from which the
loaded pull-out keeps the clearance, checked by an independent integrator."""

from __future__ import annotations

from dataclasses import asdict

import numpy as np
import pytest

import schemas
from planner.compiled.flights import Flights, flight_inputs
from planner.model.airframe import FlownVehicle, TruthModel
from planner.model.release import release_model_class
from planner.report import abort_gate as gate_module
from planner.report.abort_gate import abort_gate

PULL_OUT_STEP_S = 0.25
PULL_OUT_STEPS = 60
"""The reference flies the pull-out 15 s, in CVODES steps of a quarter second."""


def reference_lowest(plan, node: int) -> float:
    """The pull-out from ``node`` flown by CVODES (abstol = reltol = 1e-10): level, at the
    in-plane thrust limit, payload aboard; its least height above the terrain until the
    fall stops and the clearance stops shrinking."""
    scenario = plan.scenario
    release = scenario.payload.release
    inputs = flight_inputs(release_model_class(release.model))
    row = {name: i for i, name in enumerate(inputs)}
    q = np.zeros((len(inputs), PULL_OUT_STEPS))
    # The total thrust: the usable thrust, whose in-plane part is eq. 7's limit.
    q[row["thrust"]] = scenario.vehicle.usable_thrust_n
    q[row["dt"]] = PULL_OUT_STEP_S
    q[row["m_uav"]] = scenario.vehicle.mass_kg
    q[row["k_drag"]] = scenario.vehicle.drag_k_kg_per_m
    q[row["k_theta"]] = scenario.vehicle.pitch_gain_per_s
    q[row["wind_along"]] = plan.plane.wind_along
    q[row["wind_vertical"]] = plan.plane.wind_vertical
    q[row["wind_across"]] = plan.plane.wind_across
    # The plan's own model: its drag law, instant thrust, eq. 6 as printed.
    planning = FlownVehicle.of(TruthModel.planning(scenario.vehicle), scenario.vehicle)
    for name, value in asdict(planning).items():
        q[row[name]] = value
    for name, value in release.parameter_values().items():
        q[row[name]] = value
    z0 = np.array([*plan.states[node], scenario.payload.mass_kg, q[row["thrust"], 0]])
    _, grid = Flights("cvodes").chain(release.model, PULL_OUT_STEPS)(z0, q)
    states = np.vstack([z0[:5], np.asarray(grid)[:5].T])
    rise = plan.plane.rise
    height = states[:, 2] - states[:, 0] * rise
    recovered = (states[:, 3] >= 0.0) & (states[:, 3] - states[:, 1] * rise >= 0.0)
    end = int(np.argmax(recovered)) + 1 if recovered[1:].any() else len(states)
    return float(height[:end].min())


def test_the_gate_is_the_last_node_whose_pull_out_keeps_the_clearance(paper_plan):
    gate = abort_gate(paper_plan)
    assert gate is not None
    h_min = paper_plan.scenario.constraints.min_clearance_m
    # Inside the approach, well before the release: the dive commits the loaded vehicle.
    assert 0 < gate.node < paper_plan.release_node
    assert gate.time_s < paper_plan.release_time
    # An independent integrator agrees: from the gate the pull-out keeps h_min (to the
    # 1 cm a quarter-second CVODES sampling of the lowest point allows), from the next
    # node it does not.
    assert reference_lowest(paper_plan, gate.node) >= h_min - 0.01
    assert reference_lowest(paper_plan, gate.node + 1) < h_min
    assert gate.pull_out_clearance_m == pytest.approx(
        reference_lowest(paper_plan, gate.node), abs=0.05
    )
    rise = paper_plan.plane.rise
    px, _, pz, _, _ = paper_plan.states[gate.node]
    assert gate.height_m == pytest.approx(pz - px * rise)


def test_a_finer_step_moves_the_gate_by_no_node(paper_plan, monkeypatch):
    coarse = abort_gate(paper_plan)
    monkeypatch.setattr(gate_module, "STEP_S", 0.01)
    fine = abort_gate(paper_plan)
    assert coarse is not None and fine is not None
    assert fine.node == coarse.node
    assert fine.pull_out_clearance_m == pytest.approx(coarse.pull_out_clearance_m, abs=0.02)


def test_the_plan_carries_the_gate_on_its_path(paper_result):
    plan = schemas.Plan.model_validate(paper_result.to_dict())
    gate = plan.abort_gate
    assert gate is not None and plan.release is not None
    assert gate.time_s < plan.release.time_s
    assert gate.pull_out_min_clearance_m >= plan.request.constraints.min_clearance_m - 1e-6
    # On the planned path: the sampled trajectory passes through the gate's position.
    samples = np.array([s.position_m for s in plan.trajectory])
    times = np.array([s.t_s for s in plan.trajectory])
    at = np.array([np.interp(gate.time_s, times, samples[:, i]) for i in range(3)])
    assert np.allclose(at, gate.position_m, atol=0.05)


def test_a_vehicle_too_low_to_pull_out_anywhere_has_no_gate(paper_plan):
    from dataclasses import replace

    # A clearance above the start: not even the first node's pull-out keeps it.
    constraints = replace(paper_plan.scenario.constraints, min_clearance_m=40.0)
    low = replace(paper_plan, scenario=replace(paper_plan.scenario, constraints=constraints))
    assert abort_gate(low) is None


def _pull_outs_by_the_general_model(plan, nodes: np.ndarray) -> np.ndarray:
    """pull_out_clearances flown with state_derivative and Manoeuvre.in_plane_limit."""
    from planner.model.dynamics import rk4_step, state_derivative

    v, ground = plan.scenario.vehicle, plan.ground
    mass, zero = v.mass_kg + plan.scenario.payload.mass_kg, np.zeros(len(nodes))

    def derivative(x):
        limit = plan.in_plane_limit(np.column_stack(x))
        p = plan.plane
        return state_derivative(
            x, zero, limit, mass, v.drag_k_kg_per_m, v.pitch_gain_per_s, p.wind_along,
            p.wind_vertical, ops=np, wind_across=p.wind_across, vector=plan.drag_vector,
        )  # fmt: skip

    x = list(plan.states[nodes].T.copy())
    lowest = x[2] - ground.height_m(x[0])
    flying = np.ones(len(nodes), dtype=bool)
    for _ in range(int(round(gate_module.LIMIT_S / gate_module.STEP_S))):
        x = rk4_step(derivative, x, gate_module.STEP_S)
        height = x[2] - ground.height_m(x[0])
        lowest = np.where(flying, np.minimum(lowest, height), lowest)
        flying &= ~((x[3] >= 0.0) & (x[3] - x[1] * ground.slope(x[0]) >= 0.0))
        if not flying.any():
            break
    return lowest


@pytest.mark.parametrize("drag", ["vector", "per_axis"])
def test_the_pull_outs_are_the_general_models_to_the_bit(paper_plan, drag):
    # The gate's own derivative computes eq. 2's drag once: the same numbers as the
    # general state_derivative with the in-plane limit, with eq. 2 and with eq. 13.
    from dataclasses import replace

    vehicle = replace(paper_plan.scenario.vehicle, drag_model=drag)
    plan = replace(paper_plan, scenario=replace(paper_plan.scenario, vehicle=vehicle))
    nodes = np.arange(plan.release_node + 1)
    assert plan.drag_vector == (1.0 if drag == "vector" else 0.0)
    ours = gate_module.pull_out_clearances(plan, nodes)
    assert np.array_equal(ours, _pull_outs_by_the_general_model(plan, nodes))
