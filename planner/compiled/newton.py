"""A warm re-plan by active-set Newton steps on the KKT conditions, with a banded solve.

A re-plan starts next to its optimum (the shifted guess and the moved multipliers of
:mod:`planner.replan.warm`), where the active set is known: the multipliers name
the bounds and the clearance rows (eq. 18) that hold. Newton's method on the
first-order conditions of the NLP of eqs. 12-18, with each inequality either held
at its bound or released (the primal-dual active-set rule), converges there in two
or three steps to the exact optimum. IPOPT takes as many iterations, each one a
new MUMPS factorisation and its bookkeeping (bench/HISTORY.md has the costs);
here a step is one evaluation of the
Jacobian and the Hessian and one banded LU (LAPACK ``dgbsv``), since multiple
shooting (eq. 16) couples each interval only to its neighbours: the stage
durations and the fall time, which every interval sees, form a small border
solved through its Schur complement.

The step solves, with a_i = 1 for the constraints held and 0 for the rest::

    [ H      J^T A    I_x A_x ] [dw   ]   [ -grad f             ]
    [ A J    A - I    0       ] [lam_g] = [ A (b_g - g(w))      ]
    [ A_x    0        A_x - I ] [lam_x]   [ A_x (b_x - w)       ]

(a released row reads lam = 0, a held one J dw = b - g). :meth:`NewtonSolver.solve`
returns None when the step does not converge in a few iterations, the active set
keeps changing, a multiplier has the wrong sign, or the factorisation is singular:
the caller then solves with IPOPT, as before.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.linalg import lapack
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import reverse_cuthill_mckee

MAX_STEPS = 6
"""Newton steps before giving up (a warm re-plan needs 2-4)."""
STATIONARITY_TOL = 1e-7
"""Largest |grad f + J^T lam_g + lam_x| accepted (cost units per variable unit)."""
FEASIBILITY_TOL = 1e-8
"""Largest violation of a constraint or bound accepted."""
BORDER_DEGREE = 24
"""An unknown coupled to more than this many others is in the border (the durations,
the fall time), not in the band."""


@dataclass
class NewtonResult:
    """What the Newton steps found: the point, its multipliers and figures."""

    w: np.ndarray
    lam_w: np.ndarray
    lam_g: np.ndarray
    g: np.ndarray
    cost: float
    steps: int


class _Sparse:
    """A CasADi function evaluated on buffers, sparse outputs as their nonzeros."""

    def __init__(self, function: ca.Function) -> None:
        self.function = function
        self._buffer, self._evaluate = function.buffer()
        self.inputs = [np.zeros(function.nnz_in(i)) for i in range(function.n_in())]
        self.outputs = [np.zeros(function.nnz_out(i)) for i in range(function.n_out())]
        for i, array in enumerate(self.inputs):
            self._buffer.set_arg(i, memoryview(array))  # type: ignore[call-arg, arg-type]
        for i, array in enumerate(self.outputs):
            self._buffer.set_res(i, memoryview(array))  # type: ignore[call-arg, arg-type]

    def __call__(self, *args: np.ndarray | float) -> list[np.ndarray]:
        for array, value in zip(self.inputs, args, strict=True):
            array[:] = value
        self._evaluate()
        if self._buffer.ret() != 0:
            raise RuntimeError(f"{self.function.name()} failed")
        return self.outputs


class _KKTPattern:
    """Where each entry of the KKT matrix goes: the band (LAPACK storage) or the border.

    Entries come in a fixed order (:meth:`NewtonSolver._values`); the permutation
    puts the border last and orders the rest by reverse Cuthill-McKee.
    """

    def __init__(self, rows: np.ndarray, cols: np.ndarray, size: int) -> None:
        graph = coo_matrix((np.ones(rows.size), (rows, cols)), shape=(size, size)).tocsr()
        degree = np.diff((graph + graph.T).tocsr().indptr)
        border = degree > BORDER_DEGREE
        # An unknown tied only to the border (a duration's bound multiplier) joins it,
        # or the band would hold a row that vanishes when its bound is held.
        inner = np.flatnonzero(~border)
        band_graph = graph[inner][:, inner]
        lonely = np.diff(((band_graph + band_graph.T) != 0).tocsr().indptr) <= 1
        border[inner[lonely]] = True
        inner = np.flatnonzero(~border)
        order = reverse_cuthill_mckee(graph[inner][:, inner].tocsr(), symmetric_mode=False)
        self.permutation = np.concatenate([inner[order], np.flatnonzero(border)])
        self.size, self.n_band = size, inner.size
        where = np.empty(size, dtype=np.intp)
        where[self.permutation] = np.arange(size)
        pr, pc = where[rows], where[cols]
        in_band = (pr < self.n_band) & (pc < self.n_band)
        self.lower = self.upper = int(np.max(np.abs(pr[in_band] - pc[in_band]), initial=0))
        height = 2 * self.lower + self.upper + 1
        self.band_shape = (height, self.n_band)
        self.band_entries = np.flatnonzero(in_band)
        self.band_index = (self.lower + self.upper + pr[in_band] - pc[in_band]) * self.n_band + pc[
            in_band
        ]
        n_border = size - self.n_band
        self.border_shape = (self.n_band, n_border)
        self.parts = {}
        for name, mask, shape, r, c in (
            (
                "B",
                (pr < self.n_band) & (pc >= self.n_band),
                self.border_shape,
                pr,
                pc - self.n_band,
            ),
            (
                "C",
                (pr >= self.n_band) & (pc < self.n_band),
                self.border_shape[::-1],
                pr - self.n_band,
                pc,
            ),
            (
                "D",
                (pr >= self.n_band) & (pc >= self.n_band),
                (n_border, n_border),
                pr - self.n_band,
                pc - self.n_band,
            ),
        ):
            self.parts[name] = (np.flatnonzero(mask), r[mask] * shape[1] + c[mask], shape)

    def solve(self, values: np.ndarray, rhs: np.ndarray) -> np.ndarray | None:
        """K z = rhs for the entries ``values``; None when K is singular."""
        band = np.zeros(self.band_shape)
        band.flat[self.band_index] = values[self.band_entries]
        blocks = {}
        for name, (entries, index, shape) in self.parts.items():
            block = np.zeros(shape)
            block.flat[index] = values[entries]
            blocks[name] = block
        r = rhs[self.permutation]
        top, bottom = r[: self.n_band], r[self.n_band :]
        # A [Y y] = [B r_top], then the border from its Schur complement D - C Y.
        _, _, solved, info = lapack.dgbsv(
            self.lower, self.upper, band, np.column_stack([blocks["B"], top])
        )
        if info != 0:
            return None
        y_border, y = solved[:, :-1], solved[:, -1]
        schur = blocks["D"] - blocks["C"] @ y_border
        try:
            z_border = np.linalg.solve(schur, bottom - blocks["C"] @ y)
        except np.linalg.LinAlgError:
            return None
        z = np.empty(self.size)
        z[self.permutation] = np.concatenate([y - y_border @ z_border, z_border])
        return z


def _held(values, lam, lower, upper):
    """The primal-dual active-set rule: which rows (or bounds) are held, at which value.

    CasADi's sign convention: a multiplier is negative at a lower bound and positive
    at an upper one. A row is held at its lower bound when ``lam + (v - lower) < 0``
    (an equality always); released rows get lam = 0 from the step.
    """
    at_lower = (lam + (values - lower) < 0.0) | (lower == upper)
    at_upper = (lam + (values - upper) > 0.0) & ~at_lower
    held = at_lower | at_upper
    target = np.where(at_lower, lower, np.where(at_upper, upper, 0.0))
    return (
        held.astype(float),
        target,
        np.packbits(at_lower).tobytes() + np.packbits(at_upper).tobytes(),
    )


class NewtonSolver:
    """Active-set Newton steps on one NLP (the module docstring), from a warm start.

    ``solver`` is the problem's IPOPT ``nlpsol`` (on the compiled library or the VM):
    the gradient, Jacobian and Hessian functions it calls are the ones used here.
    """

    def __init__(self, solver: ca.Function, lbg: np.ndarray, ubg: np.ndarray) -> None:
        self._grad = _Sparse(solver.get_function("nlp_grad_f"))
        self._jac = _Sparse(solver.get_function("nlp_jac_g"))
        self._hess = _Sparse(solver.get_function("nlp_hess_l"))
        self.lbg, self.ubg = lbg, ubg
        self.n = n = self._grad.function.nnz_in(0)
        self.m = m = lbg.size
        jr, jc = (np.asarray(v) for v in self._jac.function.sparsity_out(1).get_triplet())
        hr, hc = (np.asarray(v) for v in self._hess.function.sparsity_out(0).get_triplet())
        self._jr, self._jc = jr, jc
        # IPOPT's Hessian is its upper triangle: mirror the entries off the diagonal.
        self._mirror = np.flatnonzero(hr < hc) if np.all(hr <= hc) else np.zeros(0, np.intp)
        eye_n, eye_m = np.arange(n), np.arange(m)
        rows = np.concatenate(
            [hr, hc[self._mirror], jc, n + jr, eye_n, n + m + eye_n, n + eye_m, n + m + eye_n]
        )
        cols = np.concatenate(
            [hc, hr[self._mirror], n + jr, jc, n + m + eye_n, eye_n, n + eye_m, n + m + eye_n]
        )
        self.pattern = _KKTPattern(rows, cols, 2 * n + m)

    def _values(self, hessian, jacobian, held_g, held_x):
        """The KKT matrix's entries, in the order of the pattern's rows and columns."""
        scaled = jacobian * held_g[self._jr]
        return np.concatenate(
            [
                hessian,
                hessian[self._mirror],
                scaled,
                scaled,
                held_x,
                held_x,
                held_g - 1.0,
                held_x - 1.0,
            ]
        )

    def solve(self, w, p, lbx, ubx, lam_w, lam_g) -> NewtonResult | None:
        """Newton steps from (w, lam_w, lam_g); None unless they converge (module docstring)."""
        try:
            return self._steps(w, p, lbx, ubx, lam_w, lam_g)
        except RuntimeError:
            # A step out of the functions' domain (NaN in the bucket's outflow root):
            # not converged, IPOPT solves it.
            return None

    def _steps(self, w, p, lbx, ubx, lam_w, lam_g) -> NewtonResult | None:
        n, m = self.n, self.m
        w, lam_x, lam_g = (np.array(v, dtype=float) for v in (w, lam_w, lam_g))
        previous = None
        for step in range(MAX_STEPS + 1):
            cost, gradient = (a.copy() for a in self._grad(w, p))
            g, jacobian = (a.copy() for a in self._jac(w, p))
            held_g, target_g, key_g = _held(g, lam_g, self.lbg, self.ubg)
            held_x, target_x, key_x = _held(w, lam_x, lbx, ubx)
            key = key_g + key_x
            if key == previous and self._converged(
                w, g, gradient, jacobian, lam_g, lam_x, lbx, ubx
            ):
                return NewtonResult(w, lam_x, lam_g, g, float(cost[0]), step)
            if step == MAX_STEPS or not np.all(np.isfinite(jacobian)):
                return None
            (hessian,) = self._hess(w, p, 1.0, lam_g)
            rhs = np.concatenate([-gradient, held_g * (target_g - g), held_x * (target_x - w)])
            z = self.pattern.solve(self._values(hessian, jacobian, held_g, held_x), rhs)
            if z is None or not np.all(np.isfinite(z)):
                return None
            w, lam_g, lam_x = w + z[:n], z[n : n + m], z[n + m :]
            previous = key
        return None

    def _converged(self, w, g, gradient, jacobian, lam_g, lam_x, lbx, ubx) -> bool:
        """First-order optimality: stationarity and feasibility (the active set, unchanged
        over the last step, gives the multipliers' signs and complementarity)."""
        stationarity = gradient + lam_x
        stationarity += np.bincount(self._jc, jacobian * lam_g[self._jr], minlength=self.n)
        if np.max(np.abs(stationarity)) > STATIONARITY_TOL:
            return False
        violation = max(
            float(np.max(np.maximum(self.lbg - g, g - self.ubg), initial=0.0)),
            float(np.max(np.maximum(lbx - w, w - ubx), initial=0.0)),
        )
        return violation <= FEASIBILITY_TOL
