"""The compiled step loop flies what the numpy reference flies, and hands the rest back to it.

Every Flights field and every figure of an assessment agree to 1e-9 on drawn samples,
columns and triggers, for the three release laws, open and closed loop, in the truth
model and in the planning model (the other drag and authority branches); a wind profile
takes the numpy path and gets its answer.
"""

import contextlib
import math
import os
import re
from dataclasses import fields, replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from planning_model import in_planning_model

from planner.risk import Uncertainty, assess
from planner.risk import compiled as compiled_loop
from planner.risk.columns import IMPACT, STUCK, TIME, Columns
from planner.risk.montecarlo import draw_samples, nominal_tracking
from planner.risk.simulate import Flights, Run, fly, fly_steps, start_state
from planner.sim import kernel
from planner.sim.grid import step_grid
from planner.sim.mass import release_law
from planner.sim.tracker import TrackerWeights

GRADUAL = {
    model: {
        "payload": {"mass_kg": 0.85, "release": {"model": model}},
        "constraints": {"heading_deg": 0.0},
        "risk": {"samples": 0},
        "conventional": {"enabled": False},
    }
    for model in ("pump", "bucket")
}
PROFILED = {
    "payload": {"mass_kg": 0.85},
    "environment": {
        "wind": {
            "speed_mps": 5.0,
            "from_bearing_deg": 120.0,
            "profile": {"model": "power_law", "reference_height_m": 10.0, "exponent": 0.35},
        }
    },
    "constraints": {"heading_deg": 300.0},
    "nodes": {"approach": 16, "release": 4, "recovery": 16},
    "risk": {"samples": 0},
    "conventional": {"enabled": False},
}
RTOL = ATOL = 1e-9


@contextlib.contextmanager
def engine(name: str):
    """Every Monte Carlo inside flies ``name`` ("numpy": the reference)."""
    before = os.environ.get(compiled_loop.ENGINE_ENV)
    os.environ[compiled_loop.ENGINE_ENV] = name
    try:
        yield
    finally:
        if before is None:
            del os.environ[compiled_loop.ENGINE_ENV]
        else:
            os.environ[compiled_loop.ENGINE_ENV] = before


@pytest.fixture(scope="module")
def plans(planner, paper_plan):
    """(name, plan): the three release laws in the truth model and the planning model."""
    out = {"immediate": paper_plan}
    for model, request in GRADUAL.items():
        result = planner.plan(request, max_wall_s=30.0)
        assert result.status == "optimal", result.reason
        out[model] = result.manoeuvre
    return [*out.items(), *((f"{n} planning", in_planning_model(p)) for n, p in out.items())]


@pytest.fixture(scope="module")
def trackings(plans):
    return {name: nominal_tracking(plan, TrackerWeights()) for name, plan in plans}


def assert_same_flights(reference: Flights, other: Flights) -> None:
    for f in fields(Flights):
        a, b = getattr(reference, f.name), getattr(other, f.name)
        if f.name == "release":
            for g in fields(a):
                np.testing.assert_allclose(getattr(b, g.name), getattr(a, g.name), RTOL, ATOL)
        elif a is None:
            assert b is None, f.name
        elif a.dtype == bool:
            assert np.array_equal(a, b), f.name
        else:
            np.testing.assert_allclose(b, a, RTOL, ATOL, err_msg=f.name)


def assert_same_figures(reference, other, path="") -> None:
    if isinstance(reference, dict):
        assert set(reference) == set(other), path
        for key in reference:
            assert_same_figures(reference[key], other[key], f"{path}/{key}")
    elif isinstance(reference, list):
        assert len(reference) == len(other), path
        for i, (a, b) in enumerate(zip(reference, other, strict=True)):
            assert_same_figures(a, b, f"{path}[{i}]")
    elif isinstance(reference, float) and not isinstance(reference, bool):
        assert math.isclose(other, reference, rel_tol=RTOL, abs_tol=ATOL) or (
            math.isnan(reference) and math.isnan(other)
        ), (path, reference, other)
    else:
        assert reference == other, path


def fly_both(plan, tracking, draws, sample, trigger, record):
    steps = 2 if tracking is not None else 1
    grid = step_grid(plan, steps)
    assert compiled_loop.covers(grid)
    args = (grid, release_law(plan), plan.states[0], draws, sample, trigger, tracking, record)
    with engine("numpy"):
        reference = fly(*args)
    return reference, fly(*args)


@pytest.mark.parametrize("closed", [False, True], ids=["open_loop", "closed_loop"])
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_the_compiled_flights_are_the_numpy_flights(plans, trackings, closed, data):
    name, plan = data.draw(st.sampled_from(plans), label="plan")
    samples = data.draw(st.integers(2, 9), label="samples")
    scale = data.draw(st.sampled_from([0.0, 1.0, 3.0]), label="uncertainty scale")
    u = Uncertainty()
    u = replace(
        u,
        gripper_jitter_s=scale * u.gripper_jitter_s,
        pump_start_jitter_s=scale * u.pump_start_jitter_s,
        drag_k_sigma=scale * u.drag_k_sigma,
        thrust_scale_sigma=scale * u.thrust_scale_sigma,
        position_noise_m=scale * u.position_noise_m,
    )
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1), label="seed"))
    draws = draw_samples(plan, u, samples, rng)
    # Every trigger, on columns that repeat and reorder the samples.
    sample = np.array(data.draw(st.lists(st.integers(0, samples - 1), min_size=3, max_size=12)))
    trigger = np.array([TIME, IMPACT, STUCK] * 4)[: len(sample)]
    tracking = trackings[name] if closed else None
    record = data.draw(st.booleans(), label="record")
    reference, flown = fly_both(plan, tracking, draws, sample, trigger, record)
    assert_same_flights(reference, flown)
    # The triggers did what they are for: the clock and the predicted impact released
    # within the flight, the stuck payload never.
    released = trigger != STUCK
    assert (flown.release_time[released] <= plan.final_time).all()
    assert np.isinf(flown.release_time[~released]).all()
    if closed:
        fired = flown.release_time[trigger == IMPACT]
        assert (fired < plan.final_time).all() and np.isfinite(fired).all()


@pytest.mark.parametrize("model", ["immediate", "pump", "bucket"])
def test_the_compiled_assessment_is_the_numpy_assessment(plans, model):
    plan = dict(plans)[model]
    with engine("numpy"):
        reference = assess(plan, Uncertainty(), samples=24, seed=4)
    figures = assess(plan, Uncertainty(), samples=24, seed=4)
    assert_same_figures(reference, figures)
    # A real dispersion, so the comparison compared something.
    assert reference["closed_loop"]["landing_along_m"]["std"] > 0.01


def test_a_wind_profile_takes_the_numpy_path_and_gets_its_answer(planner):
    result = planner.plan(PROFILED, max_wall_s=60.0)
    assert result.status == "optimal", result.reason
    plan = result.manoeuvre
    grid = step_grid(plan, 1)
    assert grid.wind is not None and not compiled_loop.covers(grid)
    # The same plan with its profile dropped is the compiled loop's: it flies other air.
    assert compiled_loop.covers(replace(grid, wind=None))
    draws = draw_samples(plan, Uncertainty(), 4, np.random.default_rng(3))
    args = (grid, release_law(plan), plan.states[0], draws, np.arange(4), np.full(4, TIME))
    with engine("numpy"):
        reference = fly(*args)
    flown = fly(*args)
    assert_same_flights(reference, flown)
    uniform = fly(replace(grid, wind=None), *args[1:])
    assert np.abs(uniform.release.p_x - flown.release.p_x).max() > 1e-3


def test_the_predicate_sends_a_dem_obstacles_and_symbols_to_numpy(paper_plan):
    grid = step_grid(paper_plan, 1)
    assert compiled_loop.covers(grid)
    assert not compiled_loop.covers(replace(grid, ground=object()))
    assert not compiled_loop.covers(replace(grid, obstacles=(object(),)))
    symbolic = replace(grid.flown, motor_time_constant_s=np.float64(0.02).reshape(1))
    assert not compiled_loop.covers(replace(grid, flown=symbolic))
    with engine("numpy"):
        assert not compiled_loop.covers(grid)


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cuts=st.lists(st.integers(1, 60), min_size=1, max_size=3, unique=True))
def test_a_flight_flown_in_segments_is_the_reference_flown_in_segments(plans, trackings, cuts):
    # The closed loop that re-plans flies its columns a segment at a time
    # (planner.replan.closed_loop): the compiled loop resumes where it stopped.
    name, plan = plans[0]
    grid = step_grid(plan, 2)
    draws = draw_samples(plan, Uncertainty(), 5, np.random.default_rng(8))
    bounds = [0, *sorted(min(c, grid.steps) for c in cuts), grid.steps]

    def segmented() -> Flights:
        cols = Columns(draws, np.r_[np.arange(5), np.arange(5)], np.repeat([TIME, IMPACT], 5))
        run = Run(
            grid,
            release_law(plan),
            cols,
            start_state(grid, plan.states[0], draws.thrust_scale[cols.sample]),
        )
        gusts = cols.air_at_steps(grid)
        for k0, k1 in zip(bounds, bounds[1:], strict=False):
            fly_steps(run, range(k0, k1), trackings[name], gusts)
        run.finish()
        return run.flights()

    with engine("numpy"):
        reference = segmented()
    assert_same_flights(reference, segmented())


def test_the_warm_up_compiles_the_signature_every_flight_uses(plans, trackings):
    assert compiled_loop.warm_up() < 60.0
    name, plan = plans[1]
    draws = draw_samples(plan, Uncertainty(), 3, np.random.default_rng(1))
    s, t = np.arange(3), np.full(3, IMPACT)
    fly_both(plan, trackings[name], draws, s, t, True)
    fly_both(plan, None, draws, s, t, False)
    # One compiled version: the warm-up's types are the flights' (no compile on a plan).
    assert len(kernel.fly_columns.signatures) == 1
    assert len(kernel.level_off_columns.signatures) == 1


def test_the_kernels_constants_are_the_references():
    # Written into the kernel's own file so its cache key covers them (its docstring).
    from planner.model.constants import GRAVITY_MPS2
    from planner.model.dynamics import AIRSPEED_FLOOR_M2_S2
    from planner.risk.columns import MEASURED_ROWS
    from planner.sim.trigger import ARM_S, WINDOW_S

    assert kernel._G == GRAVITY_MPS2 and kernel._FLOOR == AIRSPEED_FLOOR_M2_S2
    assert (kernel._ARM_S, kernel._WINDOW_S, kernel._IMPACT) == (ARM_S, WINDOW_S, IMPACT)
    assert list(kernel._MEASURED) == MEASURED_ROWS


def test_the_kernels_are_compiled_without_reference_counting():
    # Its inlined helpers' array arguments cost an atomic incref/decref pair each per
    # column and step with numba's reference counting on (half the loop's time); the
    # flights it flies with it off are the reference's (the tests above).
    assert kernel.fly_columns.targetoptions["_nrt"] is False
    assert kernel.level_off_columns.targetoptions["_nrt"] is False


@settings(max_examples=300, deadline=None)
@given(st.floats(-1e5, 1e5, allow_nan=False))
def test_the_kernels_sine_and_cosine_are_libms_within_2_ulp(x):
    sine, cosine = kernel.sincos(x)
    for mine, libm in ((sine, math.sin(x)), (cosine, math.cos(x))):
        assert abs(mine - libm) <= 2.0 * math.ulp(max(abs(libm), 2.0**-1022)) + 2.0**-60


@pytest.mark.parametrize("x", [math.nan, math.inf, -math.inf])
def test_the_kernels_sine_and_cosine_of_nan_and_inf_are_nan(x):
    assert all(math.isnan(v) for v in kernel.sincos(x))


def test_the_rk4_pass_over_the_columns_vectorises():
    # Its point (bench/README.md, issue 39): a branch or call added to the step, or the
    # run-time check limit gone, leaves it scalar, 5x slower and still right.
    import numba

    rk4 = numba.njit(kernel._rk4_columns.py_func)
    args = (np.ones((2, 9, 4)), np.ones((16, 4)), np.ones((13, 4)), 0.1, (1.0, 0.025, 1.0, 1.0))
    rk4(*args, kernel.decays(0.1, 0.025))
    assert re.search(r"<\d+ x double>", rk4.inspect_llvm(rk4.signatures[0]))
