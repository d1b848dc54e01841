"""The blocked Lagrangian Hessian is CasADi's, for every release model and heading mode."""

import functools

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.hessian import blocked_hessian
from planner.ocp import PARAMETERS, DropProblem, ProblemShape

SHAPES = [
    ProblemShape(model, 4, 0 if model == "immediate" else 3, 5, free)
    for model in ("immediate", "pump", "bucket")
    for free in (False, True)
]


@functools.cache
def _pair(shape: ProblemShape) -> tuple[DropProblem, ca.Function, ca.Function]:
    problem = DropProblem(shape)  # on CasADi's VM: no library is loaded in the tests' cache
    vm = ca.nlpsol("vm", "ipopt", problem._nlp, {"print_time": False})
    reference = vm.get_function("nlp_hess_l")
    return problem, reference, blocked_hessian(problem, reference)


@pytest.mark.parametrize("shape", SHAPES, ids=lambda s: f"{s.release_model}-{s.heading_free}")
@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), sigma=st.floats(0.0, 10.0))
def test_blocked_hessian_equals_casadis(shape, seed, sigma):
    problem, reference, blocked = _pair(shape)
    assert blocked.sparsity_out(0) == reference.sparsity_out(0)
    rng = np.random.default_rng(seed)
    # Any point, not only feasible ones: the Hessian is an identity of the maths.
    x = rng.normal(0.5, 1.0, problem.layout.size)
    p = rng.uniform(0.2, 2.0, len(PARAMETERS))
    lam = rng.normal(0.0, 3.0, problem.n_constraints)
    want = np.array(reference(x, p, sigma, lam).nonzeros())
    got = np.array(blocked(x, p, sigma, lam).nonzeros())
    np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-10 * np.abs(want).max())
    # Every row plays its part: drop one interval's multipliers and the matrices part.
    row = problem.intervals[len(problem.intervals) // 2].rows[0]
    lam[row] += 1.0
    assert not np.allclose(np.array(blocked(x, p, sigma, lam).nonzeros()), got)


def test_entries_outside_casadis_sparsity_are_refused():
    # A Hessian pattern without the dynamics' entries cannot take the blocks.
    problem, reference, _ = _pair(SHAPES[0])
    w, p = problem._nlp["x"], problem._nlp["p"]
    lam = ca.SX.sym("lam", problem.n_constraints)
    sigma = ca.SX.sym("sigma")
    linear = ca.Function(
        "nlp_hess_l", [w, p, sigma, lam], [ca.SX(ca.Sparsity.diag(w.numel()))]
    )
    with pytest.raises(RuntimeError, match="outside CasADi's sparsity"):
        blocked_hessian(problem, linear)
