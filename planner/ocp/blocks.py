"""The NLP's constraints, Jacobian and Lagrangian Hessian, one small block per interval.

IPOPT evaluates the constraints g, their Jacobian and the Hessian of the
Lagrangian ``sigma f + lambda . g`` every iteration. CasADi generates each for
the whole SX problem as one straight-line C function: on the sweep mesh the
Hessian alone is 52 thousand instructions and 0.6 MB of machine code, which
with the Jacobian and MUMPS no longer fits a core's L2 cache. Inside IPOPT
it ran 4-9 times slower than in a loop of its own (16 against 70-140 us).

The multiple-shooting structure (eq. 16) makes all three sums of small pieces.
Interval k closes the rows ``X[k+1] - F(z_k)`` (and, in the release stage, those
of the release model's node variables: the bucket's ``s[j+1] - F_s``), with z_k
the interval's own variables (:func:`planner.ocp.shooting.interval_variables`). So

- its rows of g are ``X[k+1]`` minus one evaluation of F;
- its rows of the Jacobian are an identity at X[k+1] and ``-dF/dz_k``;
- its part of the Hessian is ``-lambda_k . d2F/dz_k2``, an 11 x 11 block at most,

and F is the same function for every interval of a stage, evaluated in a loop
(CasADi's map). The other rows (start, ballistic aim, clearance, heading) and
the cost touch few variables; their parts are CasADi's, generated as they are.
A constant 0/1 matrix adds every piece into its nonzero of CasADi's own
sparsity, so IPOPT gets the same numbers (to rounding) from far less code: the
sweep mesh's Hessian is 2.7 thousand instructions instead of 52, its library
0.58 MB instead of 1.43.

:func:`planner.compiled.codegen.compile_library` writes these into a problem's library
under CasADi's names (``nlp_g``, ``nlp_jac_g``, ``nlp_hess_l``); without a
library CasADi's virtual machine evaluates its own.
"""

from __future__ import annotations

from collections import defaultdict

import casadi as ca
import numpy as np

from planner.ocp.problem import DropProblem
from planner.ocp.shooting import ShootingInterval, interval_symbols


class _Scatter:
    """Where each piece's values go in a sparse output: one constant 0/1 matrix."""

    def __init__(self, sparsity: ca.Sparsity, what: str) -> None:
        self.sparsity, self.what = sparsity, what
        self.values: list = []  # column vectors of piece values, in order
        self.positions: list[int] = []  # each value's nonzero in the output

    def add(self, values, entries) -> None:
        """``values`` (a column) go to the (row, column) ``entries`` of the output."""
        self.values.append(values)
        for i, j in entries:
            position = self.sparsity.get_nz(int(i), int(j))
            if position < 0:  # would be dropped: the pieces are not CasADi's problem
                raise RuntimeError(f"{self.what} entry ({i}, {j}) is outside CasADi's sparsity")
            self.positions.append(position)

    def output(self) -> ca.MX:
        n = len(self.positions)
        matrix = ca.Sparsity.triplet(self.sparsity.nnz(), n, self.positions, list(range(n)))
        return ca.MX(self.sparsity, ca.mtimes(ca.DM(matrix, 1.0), ca.vertcat(*self.values)))


def _stages(problem: DropProblem) -> dict[tuple[str, int], list[ShootingInterval]]:
    """The intervals by (stage, intervals in the stage): one block function each."""
    stages = defaultdict(list)
    for interval in problem.intervals:
        stages[interval.stage, interval.count].append(interval)
    return stages


def _columns(symbol: ca.MX, indices: np.ndarray) -> ca.MX:
    """symbol[indices] as a matrix of the same shape (column k: interval k)."""
    return ca.reshape(symbol[indices.ravel(order="F").tolist()], *indices.shape)


def _indices(intervals: list[ShootingInterval], field: str) -> np.ndarray:
    """The intervals' ``field`` (variables, rows, following) as columns, one per interval."""
    return np.array([getattr(interval, field) for interval in intervals]).T


def _positions(intervals: list[ShootingInterval]) -> ca.DM:
    """Each interval's index j within its stage, as the row a mapped block takes."""
    return ca.DM([[interval.j for interval in intervals]])


def _symbols(problem: DropProblem, stage: str, count: int, interval: ShootingInterval):
    """:func:`interval_symbols` of one of ``problem``'s intervals."""
    size, parameters = len(interval.variables), len(problem.parameter_names)
    return interval_symbols(problem.shape, stage, count, size, parameters)


def _triplets(matrix: ca.SX) -> list[tuple[int, int]]:
    rows, cols = matrix.sparsity().get_triplet()
    return list(zip(rows, cols, strict=True))


def _rest_rows(problem: DropProblem) -> list[int]:
    """The rows of g that are no shooting interval's, in order."""
    closed = {row for interval in problem.intervals for row in interval.rows}
    return [row for row in range(problem.n_constraints) if row not in closed]


def blocked_constraints(problem: DropProblem, reference: ca.Function, jacobian: bool):
    """``nlp_jac_g`` (``jacobian``) or ``nlp_g`` of ``problem`` from interval blocks,
    with the inputs, outputs and sparsity of CasADi's ``reference``."""
    x = ca.MX.sym("x", problem.layout.size)
    p = ca.MX.sym("p", len(problem.parameter_names))
    g = _Scatter(reference.sparsity_out(0), "constraint")
    jac = _Scatter(reference.sparsity_out(1), "Jacobian") if jacobian else None
    for (stage, count), intervals in _stages(problem).items():
        z, j, p_sym, step = _symbols(problem, stage, count, intervals[0])
        d_step = ca.jacobian(-step, z)
        outputs = [-step, ca.vertcat(*d_step.nonzeros())] if jacobian else [-step]
        block = ca.Function(f"{stage}_interval_g", [z, j, p_sym], outputs)
        variables, rows = _indices(intervals, "variables"), _indices(intervals, "rows")
        following = _indices(intervals, "following")
        mapped = block.map(len(intervals), "serial").call(
            [_columns(x, variables), _positions(intervals), p]
        )
        # Row r of interval k: following[r] - F_r(z_k).
        g.add(x[following.ravel(order="F").tolist()], [(r, 0) for r in rows.ravel(order="F")])
        g.add(ca.vec(mapped[0]), [(r, 0) for r in rows.ravel(order="F")])
        if jac is not None:
            jac.add(
                ca.DM.ones(following.size),
                zip(rows.ravel(order="F"), following.ravel(order="F"), strict=True),
            )
            entries = _triplets(d_step)
            jac.add(
                ca.vec(mapped[1]),
                [(rows[a, k], variables[b, k]) for k in range(len(intervals)) for a, b in entries],
            )
    nlp = problem.nlp
    rest = _rest_rows(problem)
    g_rest = nlp["g"][rest]
    d_rest = ca.jacobian(g_rest, nlp["x"])
    outputs = [g_rest, ca.vertcat(*d_rest.nonzeros())] if jacobian else [g_rest]
    rest_values = ca.Function("rest_g", [nlp["x"], nlp["p"]], outputs).call([x, p])
    g.add(rest_values[0], [(row, 0) for row in rest])
    if jac is not None:
        jac.add(rest_values[1], [(rest[a], b) for a, b in _triplets(d_rest)])
    outputs = [g.output(), jac.output()] if jac is not None else [g.output()]
    name = "nlp_jac_g" if jacobian else "nlp_g"
    return ca.Function(name, [x, p], outputs, reference.name_in(), reference.name_out())


def blocked_hessian(problem: DropProblem, reference: ca.Function) -> ca.Function:
    """``nlp_hess_l`` of ``problem`` from interval blocks, with the inputs, outputs and
    sparsity of CasADi's ``reference`` (the upper triangle)."""
    x = ca.MX.sym("x", problem.layout.size)
    p = ca.MX.sym("p", len(problem.parameter_names))
    sigma = ca.MX.sym("lam_f")
    lam = ca.MX.sym("lam_g", problem.n_constraints)
    hessian = _Scatter(reference.sparsity_out(0), "Hessian")

    def upper(entries, variables):  # the output holds the upper triangle only
        return [tuple(sorted((variables[a], variables[b]))) for a, b in entries]

    for (stage, count), intervals in _stages(problem).items():
        z, j, p_sym, step = _symbols(problem, stage, count, intervals[0])
        lam_sym = ca.SX.sym("lam", step.numel())
        block = ca.triu(ca.hessian(-ca.dot(lam_sym, step), z)[0])
        function = ca.Function(
            f"{stage}_interval_hessian",
            [z, lam_sym, j, p_sym],
            [ca.vertcat(*block.nonzeros())],  # type: ignore[call-overload]
        )
        variables, rows = _indices(intervals, "variables"), _indices(intervals, "rows")
        mapped = function.map(len(intervals), "serial")(
            _columns(x, variables), _columns(lam, rows), _positions(intervals), p
        )
        entries = _triplets(block)
        hessian.add(
            ca.vec(mapped),
            [e for k in range(len(intervals)) for e in upper(entries, variables[:, k])],
        )

    nlp = problem.nlp
    w, rest = nlp["x"], _rest_rows(problem)
    sigma_sym = ca.SX.sym("sigma")
    lam_sym = ca.SX.sym("lam", problem.n_constraints)
    lagrangian = sigma_sym * nlp["f"] + ca.dot(lam_sym[rest], nlp["g"][rest])
    block = ca.triu(ca.hessian(lagrangian, w)[0])  # type: ignore[assignment]
    function = ca.Function(
        "rest_hessian",
        [w, nlp["p"], sigma_sym, lam_sym],
        [ca.vertcat(*block.nonzeros())],  # type: ignore[call-overload]
    )
    hessian.add(function(x, p, sigma, lam), _triplets(block))
    return ca.Function(
        "nlp_hess_l",
        [x, p, sigma, lam],
        [hessian.output()],
        reference.name_in(),
        reference.name_out(),
    )


def blocked_functions(problem: DropProblem, vm: ca.Function) -> dict[str, ca.Function]:
    """The blocked ``nlp_g``, ``nlp_jac_g`` and ``nlp_hess_l`` of ``problem``, by name, to
    replace those of ``vm`` (an ``nlpsol`` of ``problem`` on CasADi's VM) in its library."""
    return {
        "nlp_g": blocked_constraints(problem, vm.get_function("nlp_g"), jacobian=False),
        "nlp_jac_g": blocked_constraints(problem, vm.get_function("nlp_jac_g"), jacobian=True),
        "nlp_hess_l": blocked_hessian(problem, vm.get_function("nlp_hess_l")),
    }
