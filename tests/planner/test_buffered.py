"""The buffered solver call gives what CasADi's ordinary call gives, call after call."""

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.buffered import BufferedSolver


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
