"""The buffered calls give what CasADi's ordinary call gives, call after call."""

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.compiled.buffered import BufferedFunction, BufferedSolver


def _nlp() -> ca.Function:
    """A small constrained Rosenbrock: min (a - x)^2 + b (y - x^2)^2, x^2 + y^2 <= r^2, x >= lo."""
    x = ca.SX.sym("x", 2)
    p = ca.SX.sym("p", 3)  # a, b, r
    f = (p[0] - x[0]) ** 2 + p[1] * (x[1] - x[0] ** 2) ** 2
    g = x[0] ** 2 + x[1] ** 2 - p[2] ** 2
    options = {"ipopt": {"print_level": 0, "sb": "yes"}, "print_time": False}
    return ca.nlpsol("rosenbrock", "ipopt", {"x": x, "p": p, "f": f, "g": g}, options)


SOLVER = _nlp()
BOUNDS = {"lbx": np.array([-0.5, -np.inf]), "ubx": np.array([np.inf, np.inf])}
BOUNDS_G = {"lbg": np.array([-np.inf]), "ubg": np.array([0.0])}


def _plain(**inputs):
    out = SOLVER(**{k: v for k, v in inputs.items() if v is not None})
    return {k: np.array(v).ravel() for k, v in out.items()}, SOLVER.stats()


@settings(max_examples=25)
@given(
    a=st.floats(-2.0, 2.0),
    b=st.floats(1.0, 100.0),
    r=st.floats(0.3, 2.0),
    x0=st.tuples(st.floats(-0.5, 2.0), st.floats(-2.0, 2.0)),
)
def test_same_solution_and_multipliers_as_the_plain_call(a, b, r, x0):
    buffered = BufferedSolver(SOLVER)
    inputs = {"x0": np.array(x0), "p": np.array([a, b, r]), **BOUNDS, **BOUNDS_G}
    got, got_stats = buffered(**inputs)
    want, want_stats = _plain(**inputs)
    assert got_stats["return_status"] == want_stats["return_status"]
    assert got_stats["iter_count"] == want_stats["iter_count"]
    for name in ("x", "f", "g", "lam_x", "lam_g"):
        np.testing.assert_allclose(got[name], want[name], rtol=1e-12, atol=1e-12)


def test_inputs_left_out_are_the_defaults_not_the_last_call():
    buffered = BufferedSolver(SOLVER)
    inputs = {"x0": np.array([0.5, 0.5]), "p": np.array([1.0, 10.0, 1.0]), **BOUNDS, **BOUNDS_G}
    # A warm call with multipliers, then calls that leave bounds and multipliers out.
    buffered(**inputs, lam_x0=np.array([3.0, -3.0]), lam_g0=np.array([5.0]))
    got, _ = buffered(x0=inputs["x0"], p=inputs["p"], lam_x0=None)
    want, _ = _plain(x0=inputs["x0"], p=inputs["p"])
    np.testing.assert_allclose(got["x"], want["x"], rtol=1e-12)
    # Unbounded now: the unconstrained optimum (a, a^2), not the constrained one.
    np.testing.assert_allclose(got["x"], [1.0, 1.0], atol=1e-6)


def test_results_are_copies():
    buffered = BufferedSolver(SOLVER)
    first, _ = buffered(x0=np.array([0.5, 0.5]), p=np.array([1.0, 10.0, 1.0]))
    kept = first["x"].copy()
    second, _ = buffered(x0=np.array([0.0, 0.0]), p=np.array([-1.0, 10.0, 1.0]))
    np.testing.assert_array_equal(first["x"], kept)
    assert not np.allclose(second["x"], kept)


def test_unknown_input_is_named():
    buffered = BufferedSolver(SOLVER)
    with pytest.raises(KeyError, match="x_init"):
        buffered(x_init=np.zeros(2))


def test_wrong_length_input_is_an_error():
    buffered = BufferedSolver(SOLVER)
    with pytest.raises(ValueError):
        buffered(x0=np.zeros(3), p=np.array([1.0, 10.0, 1.0]))


def _matrix_function() -> ca.Function:
    """A function with a vector and a matrix input, and a vector and a matrix output."""
    z = ca.SX.sym("z", 3)
    q = ca.SX.sym("q", 2, 4)
    columns = [z[0] * q[0, j] + z[1] * q[1, j] + z[2] * j for j in range(4)]
    grid = ca.vertcat(ca.horzcat(*columns), ca.horzcat(*(c * c for c in columns)))
    return ca.Function("mixed", [z, q], [ca.sum2(grid)[0] * z, grid])


MIXED = _matrix_function()


@settings(max_examples=25)
@given(
    z=st.lists(st.floats(-10.0, 10.0), min_size=3, max_size=3),
    q=st.lists(st.floats(-10.0, 10.0), min_size=8, max_size=8),
)
def test_function_outputs_equal_the_plain_call_in_shape_and_value(z, q):
    """Matrices go in and come out column by column, as CasADi stores them."""
    q = np.array(q).reshape(2, 4)
    got = BufferedFunction(MIXED)(np.array(z), q)
    want = [np.array(out) for out in MIXED(np.array(z), q)]
    assert got[0].shape == (3,) and got[1].shape == (2, 4)
    np.testing.assert_allclose(got[0], want[0].ravel(), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(got[1], want[1], rtol=1e-12, atol=1e-12)


def test_function_results_are_copies():
    buffered = BufferedFunction(MIXED)
    first = buffered(np.ones(3), np.ones((2, 4)))
    kept = first[1].copy()
    buffered(np.zeros(3), np.zeros((2, 4)))
    np.testing.assert_array_equal(first[1], kept)


def test_function_wants_every_input():
    with pytest.raises(TypeError, match="takes 2 inputs, not 1"):
        BufferedFunction(MIXED)(np.ones(3))


def test_function_with_a_wrong_size_input_is_an_error():
    with pytest.raises(ValueError):
        BufferedFunction(MIXED)(np.ones(3), np.ones((2, 3)))


def test_sparse_inputs_are_refused():
    x = ca.SX.sym("x", ca.Sparsity.diag(3))
    with pytest.raises(ValueError, match="sparse"):
        BufferedFunction(ca.Function("diag", [x], [ca.sum1(ca.sum2(x))]))


def test_a_nan_trial_point_is_not_a_line_on_stderr(capfd):
    # bench/plans/scenarios' bucket scenario #0 of seed 1: IPOPT meets NaN and inf rows
    # (the outflow about an empty bucket) at trial points from the envelope guess and
    # backs off; CasADi printed a WARNING line for each, which says nothing to an operator.
    import sys
    from pathlib import Path

    from planner import Planner

    sys.path.insert(0, str(Path(__file__).parents[3]))  # bench/ is the repository's
    from bench.plans.scenarios import random_scenarios

    request = {**random_scenarios(1, "bucket", 1)[0], "risk": {"samples": 0}}
    plan = Planner(helper=False).plan({**request, "conventional": {"enabled": False}}, 30.0)
    assert plan.status == "optimal", plan.reason
    out, err = capfd.readouterr()
    assert "detected for output" not in out + err
