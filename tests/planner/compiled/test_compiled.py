"""Built once, called many times: compiled solvers give the same plans, every time."""

import numpy as np
import pytest

from planner import Planner
from planner.compiled.flights import Flights
from planner.model.scenario import Scenario
from planner.ocp.values import shape_for
from planner.report.verify import verify

SMALL = {
    "payload": {"mass_kg": 0.85},
    "constraints": {"heading_deg": 20.0},
    "environment": {"wind": {"speed_mps": 2.0, "from_bearing_deg": 200.0}},
    "nodes": {"approach": 8, "release": 2, "recovery": 8},
}


def _key_figures(plan):
    return (
        plan["cost"]["total"],
        plan["release"]["position_m"],
        plan["release"]["time_s"],
        plan["verification"]["miss_distance_m"],
    )


def test_the_same_request_gives_the_same_plan(planner):
    first = planner.plan(SMALL).to_dict()
    again = planner.plan(SMALL).to_dict()
    fresh = Planner().plan(SMALL).to_dict()
    assert _key_figures(first) == _key_figures(again) == _key_figures(fresh)


def test_parameters_not_rebuilds(planner):
    # Another vehicle, payload and wind use the same compiled problem.
    planner.plan(SMALL)
    built = planner.build_s
    other = {
        **SMALL,
        "payload": {"mass_kg": 0.5},
        "vehicle": {"mass_kg": 2.5, "max_thrust_n": 45.0},
        "environment": {"wind": {"speed_mps": 4.0, "from_bearing_deg": 10.0}},
    }
    assert planner.plan(other).status == "optimal"
    assert planner.build_s == built


def test_compiled_library_gives_the_same_plan(tmp_path, monkeypatch):
    monkeypatch.setenv("FIREDROP_SOLVER_CACHE", str(tmp_path))
    vm = Planner()
    before = vm.plan(SMALL).to_dict()
    scenario = Scenario.from_dict(SMALL)
    problem = vm.problem(shape_for(scenario, scenario.nodes, False))
    assert problem.library is None
    problem.compile()
    assert problem.library is not None and problem.library.parent == tmp_path
    after = vm.plan(SMALL).to_dict()
    assert after["cost"]["total"] == pytest.approx(before["cost"]["total"], abs=1e-9)
    assert np.allclose(after["release"]["position_m"], before["release"]["position_m"], atol=1e-9)
    # A new process would load the cached library instead of building the VM solver.
    loaded = Planner().problem(shape_for(scenario, scenario.nodes, False))
    assert loaded.library == problem.library


def test_fine_step_reflight_agrees_with_cvodes(planner):
    for release in (
        {"model": "immediate"},
        {"model": "pump", "aim": "centroid"},
        {"model": "bucket"},
    ):
        result = planner.plan(
            {
                **SMALL,
                "payload": {"mass_kg": 0.85, "release": release},
                "nodes": {"approach": 20, "release": 5, "recovery": 20},
            }
        )
        rk = verify(result.manoeuvre, Flights("rk"))
        reference = verify(result.manoeuvre, Flights("cvodes"))
        assert rk.impact_px == pytest.approx(reference.impact_px, abs=0.01)
        assert rk.centroid_px == pytest.approx(reference.centroid_px, abs=0.02)
        assert rk.min_clearance_m == pytest.approx(reference.min_clearance_m, abs=1e-3)
        assert rk.failure_hits_terrain == reference.failure_hits_terrain
        assert rk.max_state_error_m == pytest.approx(reference.max_state_error_m, abs=1e-3)


def test_compiled_reflight_gives_the_same_figures(tmp_path, monkeypatch, planner):
    monkeypatch.setenv("FIREDROP_SOLVER_CACHE", str(tmp_path))
    result = planner.plan({**SMALL, "payload": {"mass_kg": 0.85, "release": {"model": "bucket"}}})
    flights = Flights()
    assert not flights.compiled
    before = verify(result.manoeuvre, flights)
    flights.compile()
    assert flights.compiled and len(list(tmp_path.glob("flight_*.so"))) == 3
    after = verify(result.manoeuvre, flights)
    for name in ("impact_px", "centroid_px", "min_clearance_m", "peak_speed_mps"):
        assert getattr(after, name) == pytest.approx(getattr(before, name), abs=1e-9)
    assert after.failure_hits_terrain == before.failure_hits_terrain
    assert np.allclose(after.failure_path, before.failure_path, atol=1e-9)


def test_a_library_compiled_by_another_process_is_swapped_in(tmp_path, monkeypatch):
    # The background compile of `firedrop serve`: another process writes the library
    # while this planner solves on the VM; its next lookup adopts it, same plan.
    monkeypatch.setenv("FIREDROP_SOLVER_CACHE", str(tmp_path))
    planner = Planner(helper=False)
    before = planner.plan(SMALL).to_dict()
    scenario = Scenario.from_dict(SMALL)
    shape = shape_for(scenario, scenario.nodes, False)
    on_vm = planner.problem(shape)
    warm_built = on_vm.warm_solver
    assert on_vm.library is None
    from planner.compiled.solvers import CompiledProblem

    CompiledProblem(shape).compile()  # what the compile process does, in a problem of its own
    assert planner.problem(shape) is on_vm and on_vm.library is not None
    assert planner.problems.adopted >= 1
    assert on_vm.warm_solver is not warm_built  # the warm variant rebuilt on the library too
    after = planner.plan(SMALL).to_dict()
    assert after["cost"]["total"] == pytest.approx(before["cost"]["total"], abs=1e-9)
    assert after["status"] == before["status"] == "optimal"


def test_re_flight_steps_compiled_later_are_swapped_in(tmp_path, monkeypatch):
    monkeypatch.setenv("FIREDROP_SOLVER_CACHE", str(tmp_path))
    flights = Flights()
    on_vm = flights.chain("pump", 4)
    Flights().compile()  # another process's compile
    on_library = flights.chain("pump", 4)
    assert on_library is not on_vm
    # Any inputs will do: the two must agree on them (a hover-ish state, mild inputs).
    z0 = np.array([0.0, 30.0, 8.0, -2.0, 0.3, 1.0, 30.0])  # X, payload, the motors' thrust
    q = np.full(on_vm.function.size_in(1), 0.2)
    expected, got = on_vm.function(z0, q), on_library.function(z0, q)
    for a, b in zip(expected, got, strict=True):
        assert np.allclose(np.array(a), np.array(b), atol=1e-9)


def test_on_the_vm_a_problems_solvers_share_the_first_ones_derivatives(tmp_path, monkeypatch):
    # CasADi would build the Jacobian and the Hessian again for every option variant;
    # handed the cold solver's, a variant solves exactly as a solver built on its own.
    from planner.compiled.solver_options import FULL_VARIANTS
    from planner.compiled.solvers import VM_DERIVATIVES, CompiledProblem
    from planner.model.environment import unit_vector
    from planner.ocp.values import scenario_values
    from planner.search.guess import envelope_guess
    from planner.search.heading import window

    monkeypatch.setenv("FIREDROP_SOLVER_CACHE", str(tmp_path))  # empty: CasADi's VM
    free = {key: value for key, value in SMALL.items() if key != "constraints"}
    scenario = Scenario.from_dict(free)
    shape = shape_for(scenario, scenario.nodes, True)
    problem = CompiledProblem(shape, variants=FULL_VARIANTS)
    assert problem.library is None
    for made in VM_DERIVATIVES.values():
        shared = problem.variant("opinion").get_function(made)
        assert hash(shared) == hash(problem.solver.get_function(made)), made
    alone = CompiledProblem(shape, ipopt=FULL_VARIANTS["opinion"])  # its cold solver: built alone
    assert hash(alone.solver.get_function("nlp_hess_l")) != hash(
        problem.solver.get_function("nlp_hess_l")
    )
    values = scenario_values(scenario, window_deg=window(20.0, None, 50.0))
    guess = envelope_guess(problem, values, unit_vector(20.0))
    variant, own = problem.solve(values, guess, variant="opinion"), alone.solve(values, guess)
    assert variant.return_status == own.return_status == "Solve_Succeeded"
    assert variant.iterations == own.iterations
    np.testing.assert_array_equal(variant.w, own.w)
