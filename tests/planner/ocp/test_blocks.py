"""The blocked constraints, Jacobian and Hessian are CasADi's, for every release model,
heading mode and with or without the stuck-payload branch, the conventional drop's
envelope rows, the fire zone's keep-out rows and the obstacles' rows; and the shooting
rows both start from are F of eq. 16 flown in plain floats."""

import functools

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.model.release import RELEASE_MODELS, release_model_class
from planner.ocp.blocks import blocked_constraints, blocked_hessian
from planner.ocp.layout import ProblemShape
from planner.ocp.problem import DropProblem
from planner.ocp.shooting import interval_step

SHAPES = (
    [
        ProblemShape(model, 4, release_model_class(model).stage_intervals(3), 5, free, failsafe)
        for model in RELEASE_MODELS
        for free in (False, True)
        for failsafe in (False, True)
    ]
    + [
        # The conventional drop's envelope rows and the fire zone's keep-out rows: not shooting
        # rows, so the blocks leave them (and their derivatives) to CasADi.
        ProblemShape(
            model,
            4,
            release_model_class(model).stage_intervals(3),
            5,
            free,
            False,
            envelope,
            keep_out,
        )
        for model in RELEASE_MODELS
        for free, envelope, keep_out in (
            (False, True, False),
            (True, False, True),
            (False, True, True),
        )
    ]
    + [
        # Obstacles (fixed headings): their rows join an interval's two nodes, not shooting rows.
        ProblemShape(
            model,
            4,
            release_model_class(model).stage_intervals(3),
            5,
            False,
            failsafe,
            obstacle_polygons=1,
            obstacle_segments=1,
        )
        for model, failsafe in zip(RELEASE_MODELS[:2], (False, True), strict=True)
    ]
)


@functools.cache
def _functions(shape: ProblemShape):
    """The problem, and (CasADi's, blocked) of each of nlp_g, nlp_jac_g and nlp_hess_l."""
    problem = DropProblem(shape)  # on CasADi's VM: no library is loaded in the tests' cache
    vm = ca.nlpsol("vm", "ipopt", problem.nlp, {"print_time": False})
    pairs = {}
    for name, blocked in (
        ("nlp_g", lambda ref: blocked_constraints(problem, ref, jacobian=False)),
        ("nlp_jac_g", lambda ref: blocked_constraints(problem, ref, jacobian=True)),
        ("nlp_hess_l", lambda ref: blocked_hessian(problem, ref)),
    ):
        reference = vm.get_function(name)
        pairs[name] = (reference, blocked(reference))
    return problem, pairs


RANGES = {
    "m_uav": (1.5, 3.0),
    "m_pyld": (0.3, 1.2),
    "f_usable": (30.0, 60.0),
    "k_drag": (0.05, 0.5),
    "k_theta": (2.0, 8.0),
    # Moderate winds, so that the crosswind drag k w_perp^2 stays below the usable thrust at
    # the points drawn: beyond it eq. 7 leaves no in-plane thrust, and the symbolic limit's
    # floor (sqrt(1e-9)) differs from the float one (0), a regime no plan flies.
    "wind_e": (-4.0, 4.0),
    "wind_n": (-4.0, 4.0),
    "grad_e": (-0.4, 0.4),
    "grad_n": (-0.4, 0.4),
    "flow": (0.2, 1.0),
    "hole_area": (1e-4, 1e-3),
    "base_area": (0.01, 0.05),
    "rho_f": (800.0, 1200.0),
    "zone_radius": (2.0, 8.0),
    "plume_height": (5.0, 20.0),
    "f_min": (0.0, 10.0),
    "pitch_rate_max": (2.0, 6.0),
}
"""Parameters that shape the dynamics, over plausible values (the others anywhere in [-1, 1])."""


def _point(problem: DropProblem, rng: np.random.Generator):
    """Any point in flight, not only a feasible one: these are identities of the maths."""
    p = np.array([rng.uniform(*RANGES.get(name, (-1.0, 1.0))) for name in problem.parameter_names])
    parts = problem.layout.unpack(rng.normal(0.5, 1.0, problem.layout.size))
    counts = np.array([count for _, count in problem.shape.stages])
    parts["tau"] = counts * rng.uniform(0.05, 0.5, counts.size)
    if problem.shape.failsafe:
        parts["tau_F"] = problem.shape.failsafe_intervals * rng.uniform(0.05, 0.5, 1)
    for name in problem.release.node_variables:  # the bucket's s = sqrt(m) > 0
        parts[name] = rng.uniform(0.1, 1.0, parts[name].size)
    return problem.layout.pack(parts), p, rng.normal(0.0, 3.0, problem.n_constraints)


def _nonzeros(outputs) -> np.ndarray:
    outputs = outputs if isinstance(outputs, list | tuple) else [outputs]
    return np.concatenate([np.array(out.nonzeros()) for out in outputs])


def _shape_id(s: ProblemShape) -> str:
    return (
        f"{s.release_model}-{s.heading_free}"
        + ("-failsafe" if s.failsafe else "")
        + ("-envelope" if s.envelope else "")
        + ("-keepout" if s.keep_out else "")
        + (f"-obstacles{s.obstacle_polygons}x{s.obstacle_segments}" if s.obstacle_polygons else "")
    )


@pytest.mark.parametrize("shape", SHAPES, ids=_shape_id)
@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), sigma=st.floats(0.0, 10.0))
def test_blocked_functions_equal_casadis(shape, seed, sigma):
    problem, pairs = _functions(shape)
    x, p, lam = _point(problem, np.random.default_rng(seed))
    for name, (reference, blocked) in pairs.items():
        for out in range(reference.n_out()):
            assert blocked.sparsity_out(out) == reference.sparsity_out(out), name
        inputs = (x, p) if name != "nlp_hess_l" else (x, p, sigma, lam)
        want, got = _nonzeros(reference(*inputs)), _nonzeros(blocked(*inputs))
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12 * np.abs(want).max())
    # Each interval's multipliers play their part in the Hessian.
    _, blocked = pairs["nlp_hess_l"]
    before = _nonzeros(blocked(x, p, sigma, lam))
    lam[problem.intervals[len(problem.intervals) // 2].rows[1]] += 1.0
    assert not np.allclose(_nonzeros(blocked(x, p, sigma, lam)), before)
    if shape.failsafe:  # and so do the branch's, its first interval at the release node
        branch = [i for i in problem.intervals if i.stage == "failsafe"]
        assert len(branch) == shape.failsafe_intervals
        before = _nonzeros(blocked(x, p, sigma, lam))
        lam[branch[0].rows[3]] += 1.0
        assert not np.allclose(_nonzeros(blocked(x, p, sigma, lam)), before)
    obstacles = bool(shape.obstacle_polygons)
    for group, flag in (
        ("envelope", shape.envelope),
        ("keep_out", shape.keep_out),
        ("obstacles", obstacles),
    ):
        rows = problem.g_slices[group]
        assert (rows.stop > rows.start) == flag, group
        if flag:  # their multipliers reach the Hessian through CasADi's rest
            before = _nonzeros(blocked(x, p, sigma, lam))
            lam[rows.start + 1] += 1.0
            # (exactly: far from the keep-out's step its curvature is e^-16 small)
            assert not np.array_equal(_nonzeros(blocked(x, p, sigma, lam)), before), group


@pytest.mark.parametrize("shape", SHAPES, ids=_shape_id)
def test_each_shooting_row_is_the_next_node_less_f_flown_in_floats(shape):
    # The problem steps each interval through one CasADi function per stage; the same
    # F, called on plain floats, steps nothing symbolic, so the wiring of each interval
    # (its variables, rows and following node) is checked against the model itself.
    problem, pairs = _functions(shape)
    reference, _ = pairs["nlp_g"]
    x, p, _ = _point(problem, np.random.default_rng(7))
    g = np.array(reference(x, p)).ravel()
    for interval in problem.intervals:
        z = [float(x[i]) for i in interval.variables]
        flown = interval_step(shape, interval.stage, interval.count, z, interval.j, list(p))
        np.testing.assert_allclose(
            g[list(interval.rows)],
            x[list(interval.following)] - np.array(flown),
            rtol=1e-12,
            atol=1e-12,
        )
    if not shape.heading_free:  # the re-plans' roll-out flies the approach's F too
        parts = problem.layout.unpack(x)
        rolled = np.array(
            problem.approach_rollout()(
                parts["X"][0], parts["U"][: shape.approach].T, parts["tau"][0], p
            )
        )
        node = [float(v) for v in parts["X"][0]]
        for j in range(shape.approach):
            z = [*node, *parts["U"][j], parts["tau"][0]]
            node = interval_step(shape, "approach", shape.approach, z, j, list(p))
            np.testing.assert_allclose(rolled[:, j + 1], node, rtol=1e-12, atol=1e-12)


def test_entries_outside_casadis_sparsity_are_refused():
    # A Hessian pattern without the dynamics' entries cannot take the blocks.
    problem, _ = _functions(SHAPES[0])
    w, p = problem.nlp["x"], problem.nlp["p"]
    lam = ca.SX.sym("lam", problem.n_constraints)
    sigma = ca.SX.sym("sigma")
    diagonal = ca.Function("nlp_hess_l", [w, p, sigma, lam], [ca.SX(ca.Sparsity.diag(w.numel()))])
    with pytest.raises(RuntimeError, match="outside CasADi's sparsity"):
        blocked_hessian(problem, diagonal)
