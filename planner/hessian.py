"""The Lagrangian's Hessian of a drop problem, one small block per shooting interval.

IPOPT asks for the Hessian of the Lagrangian ``sigma f + lambda . g`` every
iteration. CasADi generates it for the whole SX problem as one straight-line
C function: on the sweep mesh 52 thousand instructions and 0.6 MB of machine
code, which with the Jacobian and MUMPS no longer fits a core's L2 cache.
Inside IPOPT it ran 4-6 times slower than in a loop of its own.

The multiple-shooting structure (eq. 16) makes the Hessian a sum of small
pieces. Interval k's rows ``X[k+1] - F(z_k)`` are linear in X[k+1], so they
only add ``-lambda_k . d2F/dz2`` over the interval's own variables z_k
(:func:`planner.ocp.interval_variables`): one block per interval, the same
function for every interval of a stage, evaluated by a loop (CasADi's map).
The remaining rows (start, ballistic aim, clearance, heading) and the cost
touch few variables; their Hessian is CasADi's, generated as it is. A
constant 0/1 matrix adds every piece into its nonzero of CasADi's own
sparsity, so IPOPT gets the same matrix (to rounding) in a tenth of the code.

:func:`planner.codegen.compile_library` writes it into a problem's library
as ``nlp_hess_l``; without a library CasADi's virtual machine keeps its own.
"""

from __future__ import annotations

from collections import defaultdict

import casadi as ca
import numpy as np

from planner.ocp import PARAMETERS, DropProblem, ShootingInterval, interval_step


def _interval_block(problem: DropProblem, stage: str, count: int, sizes: tuple[int, int]):
    """(z, lambda, j, p) -> the nonzeros of triu(d2/dz2 of -lambda . F(z)), and where
    they sit in the block (local row and column of each)."""
    z = ca.SX.sym("z", sizes[0])
    lam = ca.SX.sym("lam", sizes[1])
    j = ca.SX.sym("j")
    p = ca.SX.sym("p", len(PARAMETERS))
    step = ca.vertcat(*interval_step(problem.shape, stage, count, z, j, p))
    block = ca.triu(ca.hessian(-ca.dot(lam, step), z)[0])
    rows, cols = block.sparsity().get_triplet()
    function = ca.Function(
        f"hess_{stage}_interval", [z, lam, j, p], [ca.vertcat(*block.nonzeros())]
    )
    return function, list(zip(rows, cols, strict=True))


def _rest_hessian(problem: DropProblem, interval_rows: set[int]):
    """(w, p, sigma, lambda) -> the nonzeros of the triu Hessian of sigma f + lambda . g
    over the rows that are not a shooting interval's, as CasADi computes it, and
    where they sit (row and column of each)."""
    nlp = problem._nlp
    w, p = nlp["x"], nlp["p"]
    sigma = ca.SX.sym("sigma")
    lam = ca.SX.sym("lam", problem.n_constraints)
    rest = [row for row in range(problem.n_constraints) if row not in interval_rows]
    lagrangian = sigma * nlp["f"] + ca.dot(lam[rest], nlp["g"][rest])
    hessian = ca.triu(ca.hessian(lagrangian, w)[0])
    rows, cols = hessian.sparsity().get_triplet()
    function = ca.Function("hess_rest", [w, p, sigma, lam], [ca.vertcat(*hessian.nonzeros())])
    return function, list(zip(rows, cols, strict=True))


def blocked_hessian(problem: DropProblem, reference: ca.Function) -> ca.Function:
    """``nlp_hess_l`` of ``problem`` from interval blocks, with the inputs, outputs and
    sparsity of CasADi's ``reference`` (the solver's own ``nlp_hess_l``)."""
    sparsity = reference.sparsity_out(0)
    x = ca.MX.sym("x", problem.layout.size)
    p = ca.MX.sym("p", len(PARAMETERS))
    sigma = ca.MX.sym("lam_f")
    lam = ca.MX.sym("lam_g", problem.n_constraints)

    stages: dict[tuple[str, int], list[ShootingInterval]] = defaultdict(list)
    for interval in problem.intervals:
        stages[interval.stage, interval.count].append(interval)
    values, positions = [], []  # the pieces' values, and each value's nonzero in the output

    def place(i: int, j: int) -> None:
        position = sparsity.get_nz(*sorted((int(i), int(j))))
        if position < 0:  # would be dropped: the pieces are not CasADi's Lagrangian
            raise RuntimeError(f"Hessian entry ({i}, {j}) is outside CasADi's sparsity")
        positions.append(position)

    for (stage, count), intervals in stages.items():
        variables = np.array([interval.variables for interval in intervals]).T
        rows = np.array([interval.rows for interval in intervals]).T
        block, entries = _interval_block(problem, stage, count, (len(variables), len(rows)))
        mapped = block.map(len(intervals), "serial")(
            ca.reshape(x[variables.ravel(order="F").tolist()], *variables.shape),
            ca.reshape(lam[rows.ravel(order="F").tolist()], *rows.shape),
            ca.DM([[interval.j for interval in intervals]]),
            p,
        )
        values.append(ca.vec(mapped))
        for k in range(len(intervals)):
            for a, b in entries:
                place(variables[a, k], variables[b, k])

    rest, entries = _rest_hessian(problem, {row for i in problem.intervals for row in i.rows})
    values.append(rest(x, p, sigma, lam))
    for i, j in entries:
        place(i, j)

    scatter = ca.DM(
        ca.Sparsity.triplet(sparsity.nnz(), len(positions), positions, list(range(len(positions)))),
        1.0,
    )
    return ca.Function(
        "nlp_hess_l",
        [x, p, sigma, lam],
        [ca.MX(sparsity, ca.mtimes(scatter, ca.vertcat(*values)))],
        reference.name_in(),
        reference.name_out(),
    )
