"""The HPIPM arm of :mod:`bench.replan.probe_rti`: ``sqpmethod`` with CasADi's ``hpipm``
conic (a Riccati interior-point QP over the stages) in real-time-iteration form.

HPIPM takes the QP stage by stage: variables ``[x0 u0 x1 u1 ... xN]``, rows ``[gap0
path0 gap1 path1 ... pathN]``, each gap row diagonal in x_{k+1}, the Hessian block-diagonal
by stage. The planner's NLP (``planner/ocp/layout.py``) is not in that order (X, then U,
then the stage durations, the fall time, the release model's node variables and the
heading, which every interval of eq. 16 reads), so the arm runs on the stage-wise lift of
:func:`bench.replan.probe_fatrop_planner.lift` (every global a constant state copied
through the stages), whose ``N, nx, nu, ng`` are HPIPM's too. The start (the re-plan's
shifted guess and moved multipliers) is mapped into the lifted order, ``iterations`` SQP
steps are taken with no line search, and the lifted answer is mapped back to the
planner's w. A row coupling two nodes other than through eq. 16 (the pump's and the
bucket's centroid aim) cannot be lifted: such re-plans are counted as not lifted.
"""

from __future__ import annotations

import contextlib
import tempfile
from dataclasses import dataclass

import casadi as ca
import numpy as np

from bench.replan.probe_fatrop_planner import Lifted, _rows_by_stage, _stage_of_variables, lift
from planner.ocp.layout import ProblemShape


def sqp_steps(qpsol: str, qp_options: dict, iterations: int) -> dict:
    """sqpmethod's options for ``iterations`` full steps of ``qpsol`` (no line search, no
    printing, no error on a failed QP): the real-time iterations of both probes."""
    return {
        "qpsol": qpsol,
        "qpsol_options": qp_options,
        "max_iter": iterations,
        "max_iter_ls": 0,
        "print_header": False,
        "print_iteration": False,
        "print_status": False,
        "print_time": False,
        "error_on_fail": False,
        "calc_lam_p": False,
    }


HPIPM_OPTIONS = {"mode": "robust", "iter_max": 100}


@dataclass
class HpipmRti:
    """The lifted NLP of one problem shape, its row map and its solvers by arm."""

    lifted: Lifted
    rows: np.ndarray  # lifted row -> the planner's row (-1: a copy row G_{k+1} = G_k)
    solvers: dict[tuple[str, bool], ca.Function]


def lifted_rows(ocp) -> np.ndarray:
    """The planner's row of each lifted row, in :func:`lift`'s order (-1 for the copies)."""
    n = sum(count for _, count in ocp.shape.stages)
    node = _stage_of_variables(ocp)
    controls = set(range(ocp.layout.slice("U").start, ocp.layout.slice("U").stop))
    states = {
        k: [i for i in sorted(node) if node[i] == k and i not in controls] for k in range(n + 1)
    }
    n_globals = ocp.nlp["x"].numel() - len(node)
    gap_rows, path_rows = _rows_by_stage(ocp, node, states)
    out: list[int] = []
    for k in range(n + 1):
        if k < n:
            out += gap_rows[k] + [-1] * n_globals
        out += path_rows[k]
    return np.array(out)


def lifted(problem, cache: dict[ProblemShape, HpipmRti | None]) -> HpipmRti | None:
    """The lift of ``problem`` (None where a row couples two nodes), built once a shape."""
    if problem.shape not in cache:
        try:
            lifted_nlp = lift(problem.ocp)
        except SystemExit as why:  # lift's way of saying the NLP is not stage-wise
            print(f"hpipm: {problem.shape.key} not lifted ({why})")
            cache[problem.shape] = None
        else:
            cache[problem.shape] = HpipmRti(lifted_nlp, lifted_rows(problem.ocp), {})
    return cache[problem.shape]


def solver(rti: HpipmRti, convexify: str, jit: bool) -> ca.Function:
    """One SQP step of sqpmethod on the lifted NLP, hpipm's QP with the lift's stages, no
    line search; ``convexify`` is sqpmethod's ``convexify_strategy`` (HPIPM's Riccati
    recursion needs positive definite reduced Hessians, the NLP's exact one is
    indefinite); ``jit`` compiles sqpmethod's functions (its Jacobian and Lagrangian
    Hessian of the lifted NLP, which the planner's library does not hold) with ``-O1``."""
    key = (convexify, jit)
    if key not in rti.solvers:
        structure = rti.lifted.structure
        qp_options = {"error_on_fail": False, "hpipm": dict(HPIPM_OPTIONS), **structure}
        options = sqp_steps("hpipm", qp_options, 1)
        if convexify != "none":
            options.update({"convexify_strategy": convexify, "convexify_margin": 1e-6})
        if jit:
            directory = tempfile.mkdtemp(prefix="rti_hpipm_jit_")
            jit_options = {"flags": ["-O1"], "directory": directory + "/"}
            options.update(
                {"jit": True, "compiler": "shell", "jit_options": jit_options, "jit_cleanup": True}
            )
            # CasADi writes the jit's C source to the cwd whatever its directory option:
            # compile from the temporary directory, so none lands in the worktree.
            with contextlib.chdir(directory):
                rti.solvers[key] = ca.nlpsol("rti_hpipm", "sqpmethod", rti.lifted.nlp, options)
        else:
            rti.solvers[key] = ca.nlpsol("rti_hpipm", "sqpmethod", rti.lifted.nlp, options)
    return rti.solvers[key]


def steps(step: ca.Function, arguments: dict, iterations: int) -> dict:
    """``iterations`` SQP steps of the one-step solver ``step``, each from the last one's
    primal-dual answer (what sqpmethod's ``max_iter`` does with no line search, but one
    solver, one compilation, for every count)."""
    out: dict = {}
    for _ in range(iterations):
        out = step(**arguments)
        arguments = {**arguments, "x0": out["x"], "lam_x0": out["lam_x"], "lam_g0": out["lam_g"]}
    return out


def lifted_arguments(rti: HpipmRti, start: dict) -> dict:
    """The solver's arguments from the planner's (``x0, lam_x0, lam_g0, p, lbx, ubx``):
    every copy of a variable starts at its guess, its bounds and multiplier sit where the
    lift put them, a copy row's multiplier starts at 0 (its row is linear: no Hessian)."""
    lifted_nlp = rti.lifted
    size = lifted_nlp.nlp["x"].numel()
    x0, lam_x = np.zeros(size), np.zeros(size)
    lo, hi = np.full(size, -np.inf), np.full(size, np.inf)
    for i, where in enumerate(lifted_nlp.positions):
        x0[where] = start["x0"][i]
        at = lifted_nlp.bound_at[i]
        lo[at], hi[at], lam_x[at] = start["lbx"][i], start["ubx"][i], start["lam_x0"][i]
    lam_g = np.where(rti.rows >= 0, np.asarray(start["lam_g0"])[np.maximum(rti.rows, 0)], 0.0)
    return {
        "x0": x0,
        "lam_x0": lam_x,
        "lam_g0": lam_g,
        "p": start["p"],
        "lbx": lo,
        "ubx": hi,
        "lbg": lifted_nlp.lbg,
        "ubg": lifted_nlp.ubg,
    }


def planner_w(rti: HpipmRti, x: np.ndarray) -> np.ndarray:
    """The planner's w of a lifted answer (each variable where its bounds were)."""
    return np.asarray(x).ravel()[np.array(rti.lifted.bound_at)]
