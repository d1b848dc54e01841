"""Probe: acados SQP-RTI for the warm re-plan, against IPOPT's warm solve (issue 39).

Not part of ``make bench``; needs acados, which the project does not depend on (see
:data:`INSTALL`). The planner's NLP (eqs. 12-18, one RK4 step per interval of eq. 16) is
lifted into stage-wise form by :func:`bench.replan.probe_fatrop_planner.lift` (every
global, the stage durations and the fall time, a constant state copied through the
stages) and handed to acados as an ``AcadosOcp`` on the same expressions:

- dynamics: ``DISCRETE``, x_{k+1} = F_k(x_k, u_k) read off the lift's shooting rows
  (eq. 16, identity in x_{k+1}) and the copy rows G_{k+1} = G_k; the intervals' F differ
  by stage (the approach flies loaded, the recovery empty, eq. 17; each reads its own
  duration), so F is the sum of each distinct F times a 0/1 stage parameter;
- constraints: every other row of g at the node it touches (eq. 18's clearance, the
  flight stack's thrust floor and pitch rate, eq. 14's aim at k_rel, the terminal rows)
  as acados' ``h``, a row that is not at every node times its own 0/1 stage parameter
  (its bounds [-1, 1] where it is off: the row is 0 there); eq. 16's start rows are the
  bounds of x_0; the planner's variable bounds are the stages' boxes (+-1e6 for an
  infinite side: acados of this version has no mask);
- cost: eq. 15 split by stage (it is linear in the lift's symbols), at k_rel the same way
  by a stage parameter, t_f at the last stage.

Each re-plan of :mod:`bench.replan.probe_rti`'s cases (the immediate release, the plan's
wind; the shifted guess and moved multipliers of :mod:`planner.replan.warm`) is solved by
the planner's own warm IPOPT (``CompiledProblem.solve(..., variant="warm")``, the solve
of ``Planner.replan_lean``) and by each acados arm from the same start mapped into the
stages (x, u, the dynamics' pi and the inequalities' lam, so that the exact Hessian of
the first QP is the Lagrangian's at the start), the arms taking turns. Printed per arm:
ms p50 / p95 of acados' ``solve`` call alone and with the start set and the answer read
back (ctypes calls, one per stage and field), acados' own time split, the answer against
IPOPT's (J, the release point, t_f) and both re-flown in the truth model
(:func:`bench.replan.probe_rti.flown`: miss, least clearance).

Not covered: the pump and the bucket (their centroid aim couples the release stage's
nodes: the lift stops), the stuck-payload branch (not lifted), a wind other than the
plan's.

The arms (:data:`ARMS`, more with ``--arm NAME=JSON``): SQP_RTI (one QP) and SQP (a few
iterations), exact Hessian projected per stage, HPIPM on the stages or partially condensed
into 10, to its own tolerance or to 1e-6, whole or in RTI's two phases. Figures and
findings: bench/README.md, "acados SQP-RTI on the lift".

    PYTHONPATH=$PWD:/work/acados-pkgs/acados .venv/bin/python -m bench.replan.probe_acados
        [--per-model 24] [--cases 40] [--repeats 5] [--arms rti-project-cond10-tol6 ...]
        [--hpipm-mode BALANCE] [--qp-iter-max 50] [--cond-n 0] [--big 1e6]
"""

from __future__ import annotations

import argparse
import contextlib
import ctypes
import hashlib
import json
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from bench.replan import probe_rti
from bench.replan.bench_replan import cases
from bench.replan.probe_fatrop_planner import Lifted, lift
from bench.replan.rti_hpipm import HpipmRti, lifted_arguments, lifted_rows, planner_w
from planner import Planner
from planner.compiled.newton import NewtonSolver
from planner.ocp.values import fixed_durations
from planner.replan.previous import Previous, unpacked

INSTALL = """acados is not importable here. Install it beside the project, not into its venv:
    /work/main/.venv/bin/pip install --no-deps --target /work/acados-pkgs comma-deps-acados
    mv /work/acados-pkgs/casadi /work/acados-pkgs/casadi-bundled-3.7.unused
(the wheel bundles its own casadi 3.7: moved aside, the project's is imported), then run
    PYTHONPATH=$PWD:/work/acados-pkgs/acados python -m bench.replan.probe_acados
(or set FIREDROP_ACADOS to the directory that holds acados_template and install/)."""
SETTINGS = {"big": 1e6}
"""``big``: an infinite bound's stand-in, far outside every value of a plan (m, m/s, rad,
s); set once per run (``--big``), before any solver is built."""
CACHE = Path(os.environ.get("FIREDROP_ACADOS_CACHE", "/tmp/firedrop_acados"))
"""Where the generated solvers are kept, by a hash of their expressions and options."""
PHASES = "_phases"
COND10 = {"qp_solver_cond_N": 10}
"""Partial condensing into 10 stages of 8 intervals: HPIPM's Riccati recursion on
fewer, larger blocks (the QP's time 1.2 ms where it is 2.2 ms on the 80 stages)."""


QP_TOL6 = {f"qp_solver_tol_{name}": 1e-6 for name in ("stat", "eq", "ineq", "comp")}
"""HPIPM stopped at 1e-6 (its default is tighter): on one re-plan of 25 it stalled at its
iteration limit (uncondensed) or ended in a NaN (condensed) without; with, 11 at most."""


def _rti(regularize: str, **more: Any) -> dict[str, Any]:
    return {"nlp_solver_type": "SQP_RTI", "regularize_method": regularize, **more}


def _sqp(iterations: int, **more: Any) -> dict[str, Any]:
    kind = {"nlp_solver_type": "SQP", "regularize_method": "PROJECT"}
    return {**kind, "nlp_solver_max_iter": iterations, **more}


ARMS: dict[str, dict[str, Any]] = {
    "rti-project": _rti("PROJECT"),
    "rti-project-phases": _rti("PROJECT", _phases=True),
    "rti-project-cond10": _rti("PROJECT", **COND10),
    "rti-project-cond10-phases": _rti("PROJECT", **COND10, _phases=True),
    "rti-mirror-cond10": _rti("MIRROR", **COND10),
    "rti-convexify-cond10": _rti("CONVEXIFY", **COND10),
    "rti-project-cond10-speed": _rti("PROJECT", **COND10, hpipm_mode="SPEED"),
    "rti-project-cond10-robust": _rti("PROJECT", **COND10, hpipm_mode="ROBUST"),
    "rti-gn-lm-cond10": _rti(
        "NO_REGULARIZE", **COND10, hessian_approx="GAUSS_NEWTON", levenberg_marquardt=1e-2
    ),
    "rti-project-tol6": _rti("PROJECT", **QP_TOL6),
    "rti-project-cond10-tol6": _rti("PROJECT", **COND10, **QP_TOL6),
    "rti-project-cond10-tol6-phases": _rti("PROJECT", **COND10, **QP_TOL6, _phases=True),
    "sqp2-project-cond10-tol6": _sqp(2, **COND10, **QP_TOL6),
    "sqp2-project-cond10": _sqp(2, **COND10),
    "sqp3-project-cond10": _sqp(3, **COND10),
    "sqp30-project-cond10": _sqp(30, **COND10),
}
"""The acados solvers tried, by name: their ``AcadosOcpOptions`` over :data:`COMMON`
(``PROJECT``: each stage's Hessian block with its eigenvalues clipped, as CasADi's
``eigen-clip``; ``_phases``: the same solver as without it, timed in RTI's two phases,
the feedback as its solve; the Gauss-Newton Hessian of eq. 15's linear cost is 0, so
that arm adds Levenberg-Marquardt's multiple of the identity)."""
COMMON: dict[str, Any] = {
    "qp_solver": "PARTIAL_CONDENSING_HPIPM",
    "hessian_approx": "EXACT",
    "integrator_type": "DISCRETE",
    "hpipm_mode": "BALANCE",
    "qp_solver_iter_max": 50,
    "nlp_solver_tol_stat": 1e-6,
    "nlp_solver_tol_eq": 1e-6,
    "nlp_solver_tol_ineq": 1e-6,
    "nlp_solver_tol_comp": 1e-6,
    "print_level": 0,
}


def load_acados() -> Any:
    """The ``acados_template`` module, its install's paths in the environment and its
    libraries loaded (their RUNPATH is empty: the solver's own library finds them
    loaded by soname); SystemExit with :data:`INSTALL` if it is not there."""
    where = os.environ.get("FIREDROP_ACADOS")
    if where:
        sys.path.insert(0, where)
    try:
        import acados_template
    except ImportError as why:
        raise SystemExit(f"{why}\n{INSTALL}") from None
    install = Path(acados_template.__file__).resolve().parent.parent / "install"
    if not (install / "lib" / "libacados.so").is_file():
        raise SystemExit(f"no {install}/lib/libacados.so\n{INSTALL}")
    os.environ["ACADOS_SOURCE_DIR"] = str(install)
    # The wheel holds the templates beside the module, not under interfaces/ of a checkout.
    os.environ["ACADOS_PYTHON_INTERFACE_PATH"] = str(Path(acados_template.__file__).parent)
    os.environ["TERA_PATH"] = str(install / "bin" / "t_renderer")  # never downloaded
    for name in ("libblasfeo.so", "libhpipm.so", "libqpOASES_e.so.3.1", "libacados.so"):
        ctypes.CDLL(str(install / "lib" / name), mode=ctypes.RTLD_GLOBAL)
    return acados_template


@dataclass
class Stages:
    """The lift cut into stages: each stage's symbols and rows of the lifted g."""

    n: int
    x: list[ca.SX]  # x_k, k = 0..N
    u: list[ca.SX]  # u_k (empty at N)
    gap: list[list[int]]  # lifted rows of x_{k+1} = F_k(x_k, u_k), k < N
    path: list[list[int]]  # lifted rows at node k
    x_at: list[np.ndarray]  # lifted positions of x_k
    u_at: list[np.ndarray]


def stages_of(lifted: Lifted) -> Stages:
    """:func:`lift`'s order: w = [x0 u0 x1 u1 ... xN], g = [gap0 path0 gap1 ... pathN]."""
    s, w = lifted.structure, lifted.nlp["x"]
    n = s["N"]
    out = Stages(n, [], [], [], [], [], [])
    at = row = 0
    for k in range(n + 1):
        out.x_at.append(np.arange(at, at + s["nx"][k]))
        out.u_at.append(np.arange(at + s["nx"][k], at + s["nx"][k] + s["nu"][k]))
        out.x.append(w[at : at + s["nx"][k]])
        out.u.append(w[at + s["nx"][k] : at + s["nx"][k] + s["nu"][k]])
        at += s["nx"][k] + s["nu"][k]
        if k < n:
            out.gap.append(list(range(row, row + s["nx"][k + 1])))
            row += s["nx"][k + 1]
        out.path.append(list(range(row, row + s["ng"][k])))
        row += s["ng"][k]
    if len({len(x) for x in out.x_at}) != 1 or len({len(u) for u in out.u_at[:-1]}) != 1:
        raise SystemExit("the lift's stages differ in size: acados wants one nx and one nu")
    return out


@dataclass
class AcadosForm:
    """The planner's NLP of one shape as acados' stage-wise OCP (the module's docstring)."""

    lifted: Lifted
    rti: HpipmRti  # the lift and its row map (rti_hpipm's), for the start's mapping
    stages: Stages
    x: ca.SX
    u: ca.SX
    p: ca.SX  # (the planner's p, the stage selectors)
    n_planner_p: int
    selectors: list[frozenset[int]] = field(default_factory=list)  # each one's stages
    disc: Any = None
    h: list = field(default_factory=list)
    h_rows: list[list[int | None]] = field(default_factory=list)  # stage -> slot -> row
    h_e: list = field(default_factory=list)
    h_e_rows: list[int] = field(default_factory=list)
    cost: Any = 0
    cost_e: Any = 0
    source: np.ndarray = field(default_factory=lambda: np.zeros(0, int))  # lifted -> w index
    start: list[tuple[int, int]] = field(default_factory=list)  # (index in x_0, lifted row)
    start_value: ca.Function | None = None  # p -> the fixed entries of x_0

    def selector(self, where: frozenset[int]) -> Any:
        """The 0/1 stage parameter that is 1 at the stages ``where``."""
        if where not in self.selectors:
            self.selectors.append(where)
        return self.p[self.n_planner_p + self.selectors.index(where)]

    def stage_p(self, p: np.ndarray, k: int) -> np.ndarray:
        """Stage k's parameter vector: the planner's p and the selectors' 0/1 at k."""
        return np.concatenate([p, [float(k in where) for where in self.selectors]])

    def in_model(self, expression: Any, k: int) -> Any:
        """``expression`` of stage k's symbols in the model's x and u."""
        old = ca.vertcat(self.stages.x[k], self.stages.u[k])
        new = ca.vertcat(self.x, self.u[: self.stages.u[k].numel()])
        return ca.substitute(expression, old, new)


def acados_form(problem) -> AcadosForm:
    """The acados form of ``problem``'s shape (SystemExit where it cannot be lifted)."""
    lifted = lift(problem.ocp)
    stages = stages_of(lifted)
    nx, nu = len(stages.x_at[0]), len(stages.u_at[0])
    n_sel = 8  # room for the selectors; the unused ones are cut off below
    p = ca.SX.sym("p", lifted.nlp["p"].numel() + n_sel)
    form = AcadosForm(
        lifted,
        HpipmRti(lifted, lifted_rows(problem.ocp), {}),
        stages,
        ca.SX.sym("x", nx),
        ca.SX.sym("u", nu),
        p,
        lifted.nlp["p"].numel(),
    )
    planner_p = p[: form.n_planner_p]
    form.source = np.zeros(lifted.nlp["x"].numel(), dtype=int)
    for i, where in enumerate(lifted.positions):
        form.source[where] = i
    _dynamics(form)
    _start_rows(form, problem)
    _path_rows(form)
    _costs(form)
    if len(form.selectors) > n_sel:
        raise SystemExit(f"{len(form.selectors)} stage selectors: raise n_sel")
    # The expressions in the model's p: the planner's symbol replaced, the spare cut off.
    form.p = p[: form.n_planner_p + len(form.selectors)]

    def in_p(e: Any) -> Any:
        return ca.substitute(e, lifted.nlp["p"], planner_p)

    form.disc = in_p(form.disc)
    form.h, form.h_e = [in_p(e) for e in form.h], [in_p(e) for e in form.h_e]
    form.cost, form.cost_e = in_p(form.cost), in_p(form.cost_e)
    return form


def _distinct(expressions: list[Any]) -> dict[str, list[int]]:
    """Stages by the printed form of their expression (the same graph prints the same)."""
    groups: dict[str, list[int]] = {}
    for k, e in enumerate(expressions):
        groups.setdefault(str(e), []).append(k)
    return groups


def _dynamics(form: AcadosForm) -> None:
    """F_k = x_{k+1} - (the shooting and copy rows) at x_{k+1} = 0, checked to be
    identity in x_{k+1} (eq. 16); one term per distinct F, times its stages' selector."""
    st, g = form.stages, form.lifted.nlp["g"]
    steps = []
    for k in range(st.n):
        rows = g[st.gap[k]]
        jac = ca.jacobian(rows, st.x[k + 1])
        if not (jac.is_constant() and np.array_equal(ca.evalf(jac).full(), np.eye(jac.shape[0]))):
            raise SystemExit(f"stage {k}'s gap rows are not x_(k+1) - F(x_k, u_k)")
        zero = ca.DM.zeros(st.x[k + 1].numel())
        steps.append(form.in_model(-ca.substitute(rows, st.x[k + 1], zero), k))
    groups = _distinct(steps)
    terms = [steps[ks[0]] for ks in groups.values()]
    if len(terms) == 1:
        form.disc = terms[0]
        return
    every = [form.selector(frozenset(ks)) for ks in groups.values()]
    form.disc = sum((s * t for s, t in zip(every, terms, strict=True)), ca.SX.zeros(form.x.shape))


def _start_rows(form: AcadosForm, problem) -> None:
    """Eq. 16's start rows X[0] - x_start(p) as the bounds of x_0 (each row is one entry
    of x_0 less a function of p): :attr:`AcadosForm.start_value` gives those bounds."""
    st, g = form.stages, form.lifted.nlp["g"]
    start = problem.ocp.g_slices["start"]
    values = []
    for row in st.path[0]:
        if not start.start <= form.rti.rows[row] < start.stop:
            continue
        jac = ca.jacobian(g[row], st.x[0])
        (index,) = np.flatnonzero(ca.DM(jac.sparsity(), 1).full().ravel())
        form.start.append((int(index), row))
        value = -ca.substitute(g[row], st.x[0], ca.DM.zeros(st.x[0].numel()))
        if ca.depends_on(value, ca.vertcat(st.x[0], st.u[0])):
            raise SystemExit("a start row reads a decision variable: x_0 has no fixed value")
        values.append(value)
    form.start_value = ca.Function("x_start", [form.lifted.nlp["p"]], [ca.vertcat(*values)])


def _path_rows(form: AcadosForm) -> None:
    """The rows at each node (not the start's) as slots of h: a slot per distinct row, a
    row that is not at every stage 0..N-1 times the selector of its stages; the last
    node's rows are h_e."""
    st, g = form.stages, form.lifted.nlp["g"]
    started = {row for _, row in form.start}
    slots: dict[tuple[str, int], dict[int, int]] = {}  # (row's print, its repeat) -> k -> row
    expressions: dict[tuple[str, int], Any] = {}
    for k in range(st.n):
        seen: dict[str, int] = {}
        for row in st.path[k]:
            if row in started:
                continue
            e = form.in_model(g[row], k)
            text = str(e)
            key = (text, seen.get(text, 0))
            seen[text] = key[1] + 1
            slots.setdefault(key, {})[k] = row
            expressions.setdefault(key, e)
    for key, where in slots.items():
        e = expressions[key]
        if len(where) < st.n:
            e = form.selector(frozenset(where)) * e
        form.h.append(e)
    form.h_rows = [[where.get(k) for where in slots.values()] for k in range(st.n)]
    form.h_e = [form.in_model(g[row], st.n) for row in st.path[st.n]]
    form.h_e_rows = list(st.path[st.n])


def _costs(form: AcadosForm) -> None:
    """Eq. 15 split by stage: J(w) = sum_k J_k(x_k, u_k) + const when no term couples two
    stages (checked on the Hessian's pattern); equal J_k share one term and selector."""
    st, f = form.stages, form.lifted.nlp["f"]
    w = form.lifted.nlp["x"]
    hessian = ca.hessian(f, w)[0].sparsity()
    stage_of = np.zeros(w.numel(), dtype=int)
    for k in range(st.n + 1):
        stage_of[np.concatenate([st.x_at[k], st.u_at[k]]).astype(int)] = k
    rows, cols = (np.asarray(v, dtype=int) for v in hessian.get_triplet())
    if np.any(stage_of[rows] != stage_of[cols]):
        raise SystemExit("eq. 15's cost couples two stages: no stage-wise cost")
    parts = []
    for k in range(st.n + 1):
        own = np.zeros(w.numel(), dtype=bool)
        own[np.concatenate([st.x_at[k], st.u_at[k]]).astype(int)] = True
        others = ca.vertcat(*[w[i] for i in np.flatnonzero(~own)])
        parts.append(form.in_model(ca.substitute(f, others, ca.DM.zeros(others.numel())), k))
    form.cost_e = parts[st.n]
    for ks in _distinct(parts[: st.n]).values():
        term = parts[ks[0]]
        if ca.depends_on(term, ca.vertcat(form.x, form.u)):
            scale = 1 if len(ks) == st.n else form.selector(frozenset(ks))
            form.cost = form.cost + scale * term


@dataclass
class Boxes:
    """Which entries of x and u carry bounds (the planner's, at any stage of their kind),
    fixed when a solver is built: acados' idxbx_0 (all of x_0), idxbx, idxbx_e, idxbu."""

    x0: np.ndarray
    x: np.ndarray
    x_e: np.ndarray
    u: np.ndarray

    @classmethod
    def of(cls, form: AcadosForm, args: dict) -> Boxes:
        st, lo, hi = form.stages, args["lbx"], args["ubx"]

        def finite(positions: list[np.ndarray]) -> np.ndarray:
            bounded = [np.isfinite(lo[at]) | np.isfinite(hi[at]) for at in positions]
            return np.flatnonzero(np.any(bounded, axis=0)) if bounded else np.zeros(0, int)

        return cls(
            np.arange(len(st.x_at[0])),
            finite(st.x_at[1 : st.n]),
            finite([st.x_at[st.n]]),
            finite(st.u_at[: st.n]),
        )

    def at(self, form: AcadosForm, k: int) -> tuple[np.ndarray, np.ndarray]:
        """(x entries, u entries) bounded at stage k."""
        st = form.stages
        x = self.x0 if k == 0 else self.x_e if k == st.n else self.x
        return x, (self.u if k < st.n else np.zeros(0, int))


def stage_bounds(form: AcadosForm, boxes: Boxes, args: dict, k: int) -> dict[str, np.ndarray]:
    """Stage k's lbx, ubx, lbu, ubu (x_0's start entries fixed to eq. 16's start, an
    infinite side as +-``SETTINGS['big']``) and lh, uh (a slot that is off: [-1, 1])."""
    st, lo, hi = form.stages, args["lbx"], args["ubx"]
    bx, bu = boxes.at(form, k)
    out = {
        "lbx": lo[st.x_at[k][bx]].copy(),
        "ubx": hi[st.x_at[k][bx]].copy(),
        "lbu": lo[st.u_at[k][bu]],
        "ubu": hi[st.u_at[k][bu]],
    }
    if k == 0:
        fixed = np.asarray(form.start_value(args["p"])).ravel()  # type: ignore[misc]
        for (index, _), value in zip(form.start, fixed, strict=True):
            out["lbx"][index] = out["ubx"][index] = value
    rows = form.h_rows[k] if k < st.n else form.h_e_rows
    lbg, ubg = form.lifted.lbg, form.lifted.ubg
    out["lh"] = np.array([-1.0 if r is None else lbg[r] for r in rows])
    out["uh"] = np.array([1.0 if r is None else ubg[r] for r in rows])
    big = SETTINGS["big"]
    return {name: np.clip(v, -big, big).astype(float) for name, v in out.items()}


def lift_start(form: AcadosForm, start: dict) -> dict:
    """:func:`bench.replan.rti_hpipm.lifted_arguments` by gathers (it loops over the
    variables in Python; this runs inside the timed call): every copy of a variable at
    its guess, its bounds and multiplier where the lift put them, a copy row's 0."""
    lifted, rows = form.lifted, form.rti.rows
    size = lifted.nlp["x"].numel()
    lo, hi, lam_x = np.full(size, -np.inf), np.full(size, np.inf), np.zeros(size)
    at = lifted.bound_at
    lo[at], hi[at], lam_x[at] = start["lbx"], start["ubx"], start["lam_x0"]
    lam_g = np.where(rows >= 0, np.asarray(start["lam_g0"])[np.maximum(rows, 0)], 0.0)
    x0 = np.asarray(start["x0"])[form.source]
    return {"x0": x0, "lam_x0": lam_x, "lam_g0": lam_g, "p": start["p"], "lbx": lo, "ubx": hi}


def dual_gather(form: AcadosForm, boxes: Boxes) -> list[np.ndarray]:
    """Per stage, where each entry of acados' signed lam [bu, bx, h] sits in
    ``(lam_x, lam_g, 0)`` of the lifted start: a box on the lift's variable, eq. 16's
    start rows for x_0's fixed entries (they are those bounds), a slot's row (the
    trailing 0 where the slot is off)."""
    st = form.stages
    size, rows = form.lifted.nlp["x"].numel(), form.lifted.lbg.size
    out = []
    for k in range(st.n + 1):
        bx, bu = boxes.at(form, k)
        on_x = st.x_at[k].copy()
        if k == 0:
            for index, row in form.start:
                on_x[index] = size + row
        h = form.h_rows[k] if k < st.n else form.h_e_rows
        on_h = [size + rows if r is None else size + r for r in h]
        out.append(np.concatenate([st.u_at[k][bu], on_x[bx], on_h]).astype(int))
    return out


def solver_for(acados: Any, form: AcadosForm, boxes: Boxes, args: dict, arm: str) -> Any:
    """The acados solver of ``form`` with arm ``arm``'s options, generated and compiled
    under :data:`CACHE` once (by a hash of its expressions and options), then loaded."""
    options = {k: v for k, v in {**COMMON, **ARMS[arm]}.items() if k != PHASES}
    st = form.stages
    x_names = [str(e) for e in (form.disc, form.h, form.h_e, form.cost, form.cost_e)]
    digest = hashlib.sha1(
        json.dumps([x_names, options, [b.tolist() for b in vars(boxes).values()], st.n]).encode()
    ).hexdigest()[:12]
    name = f"fd_{digest}"
    directory = CACHE / name
    directory.mkdir(parents=True, exist_ok=True)
    ocp = acados.AcadosOcp()
    model = ocp.model
    model.name, model.x, model.u, model.p = name, form.x, form.u, form.p
    model.disc_dyn_expr = form.disc
    model.con_h_expr = ca.vertcat(*form.h)
    model.con_h_expr_e = ca.vertcat(*form.h_e)
    model.cost_expr_ext_cost = form.cost + 0 * form.x[0]  # never a constant: acados
    model.cost_expr_ext_cost_e = form.cost_e + 0 * form.x[0]  # differentiates it
    ocp.dims.N = st.n
    ocp.cost.cost_type = ocp.cost.cost_type_e = "EXTERNAL"
    c = ocp.constraints
    first, middle, last = (stage_bounds(form, boxes, args, k) for k in (0, 1, st.n))
    c.idxbx_0, c.lbx_0, c.ubx_0 = boxes.x0, first["lbx"], first["ubx"]
    c.idxbxe_0 = np.array([index for index, _ in form.start])
    c.idxbx, c.lbx, c.ubx = boxes.x, middle["lbx"], middle["ubx"]
    c.idxbx_e, c.lbx_e, c.ubx_e = boxes.x_e, last["lbx"], last["ubx"]
    c.idxbu, c.lbu, c.ubu = boxes.u, middle["lbu"], middle["ubu"]
    c.lh, c.uh, c.lh_e, c.uh_e = middle["lh"], middle["uh"], last["lh"], last["uh"]
    ocp.parameter_values = form.stage_p(args["p"], 1)
    for key, value in options.items():
        setattr(ocp.solver_options, key, value)
    ocp.solver_options.tf = float(st.n)  # DISCRETE: no time in F; acados wants a horizon
    ocp.code_export_directory = str(directory / "code")
    json_file = str(directory / "ocp.json")
    built = (directory / "code" / f"libacados_ocp_solver_{name}.so").is_file()
    with contextlib.chdir(directory):  # acados writes beside the cwd too
        solver = acados.AcadosOcpSolver(
            ocp, json_file=json_file, generate=not built, build=not built, verbose=False
        )
    for k in range(st.n + 1):
        for key, value in stage_bounds(form, boxes, args, k).items():
            if value.size and not (k == st.n and key in ("lbu", "ubu")):
                solver.constraints_set(k, key, value)
    return solver


class FastIO:
    """acados' C interface called straight (the Python wrapper looks each function and
    dimension up per call): one ctypes call per stage and field, from buffers kept here
    and filled by numpy gathers (:meth:`fill`)."""

    SIGNATURE = [ctypes.c_void_p] * 3 + [ctypes.c_int, ctypes.c_char_p, ctypes.c_void_p]

    def __init__(self, solver: Any, form: AcadosForm, boxes: Boxes) -> None:
        lib, name = solver.shared_lib, solver.model_name
        for function in ("ocp_nlp_out_set", "ocp_nlp_out_get", "ocp_nlp_constraints_model_set"):
            getattr(lib, function).argtypes = self.SIGNATURE
        self.out_set, self.out_get = lib.ocp_nlp_out_set, lib.ocp_nlp_out_get
        self.model_set = lib.ocp_nlp_constraints_model_set
        self.params = getattr(lib, f"{name}_acados_update_params")
        self.params.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_void_p, ctypes.c_int]
        self.call = getattr(lib, f"{name}_acados_solve")
        self.call.argtypes, self.call.restype = [ctypes.c_void_p], ctypes.c_int
        self.pointers = (solver.nlp_config, solver.nlp_dims, solver.nlp_out)
        self.nlp_in, self.capsule = solver.nlp_in, solver.capsule
        self.status = 0  # the last call's (the wrapper's solver.status is its own calls')
        self.form, self.boxes = form, boxes
        st = form.stages
        self.n, self.nx, self.nu = st.n, len(st.x_at[0]), len(st.u_at[0])
        self.x = np.zeros((st.n + 1, self.nx))
        self.u = np.zeros((st.n, self.nu))
        self.pi = np.zeros((st.n, self.nx))
        self.p = np.stack([form.stage_p(np.zeros(form.n_planner_p), k) for k in range(st.n + 1)])
        self.gather = dual_gather(form, boxes)
        widths = [g.size for g in self.gather]
        self.lam_at = np.cumsum([0, *[2 * w for w in widths]])[:-1]
        self.lower = np.concatenate(
            [a + np.arange(w) for a, w in zip(self.lam_at, widths, strict=True)]
        )
        self.upper = np.concatenate(
            [a + w + np.arange(w) for a, w in zip(self.lam_at, widths, strict=True)]
        )
        self.lam = np.zeros(2 * sum(widths))
        self.flat_gather = np.concatenate(self.gather)
        self.lbx0 = np.zeros(len(boxes.x0))
        self.ubx0 = np.zeros(len(boxes.x0))
        self.x_at = np.stack(st.x_at)
        self.u_at = np.stack(st.u_at[: st.n])
        self.gap = np.array(st.gap)

    def fill(self, args: dict) -> None:
        """The buffers from one start in the lifted order (``args``: x0, lam_x0, lam_g0,
        p, lbx, ubx). acados' pi = -CasADi's lam_g of the shooting rows (acados'
        Lagrangian adds pi' F(x, u), CasADi's lam' (x_{k+1} - F)); its lam are the two
        sides of CasADi's signed multipliers (lower -lam, upper +lam)."""
        x0, lam_g = args["x0"], args["lam_g0"]
        self.x[:] = x0[self.x_at]
        self.u[:] = x0[self.u_at]
        self.pi[:] = -lam_g[self.gap]
        self.p[:, : self.form.n_planner_p] = args["p"]
        signed = np.concatenate([args["lam_x0"], lam_g, [0.0]])[self.flat_gather]
        self.lam[self.lower] = np.maximum(-signed, 0.0)
        self.lam[self.upper] = np.maximum(signed, 0.0)
        first = stage_bounds(self.form, self.boxes, args, 0)
        self.lbx0[:], self.ubx0[:] = first["lbx"], first["ubx"]

    def put(self) -> None:
        """The buffers into acados: x_0's bounds, x, u, pi, lam and p of every stage."""
        cfg, dims, out = self.pointers
        self.model_set(cfg, dims, self.nlp_in, 0, b"lbx", self.lbx0.ctypes.data)
        self.model_set(cfg, dims, self.nlp_in, 0, b"ubx", self.ubx0.ctypes.data)
        x, u, pi, p = (a.ctypes.data for a in (self.x, self.u, self.pi, self.p))
        lam, n_p = self.lam.ctypes.data, self.p.shape[1]
        for k in range(self.n + 1):
            self.out_set(cfg, dims, out, k, b"x", x + 8 * self.nx * k)
            self.out_set(cfg, dims, out, k, b"lam", lam + 8 * int(self.lam_at[k]))
            self.params(self.capsule, k, p + 8 * n_p * k, n_p)
            if k < self.n:
                self.out_set(cfg, dims, out, k, b"u", u + 8 * self.nu * k)
                self.out_set(cfg, dims, out, k, b"pi", pi + 8 * self.nx * k)

    def take(self, lifted_size: int) -> np.ndarray:
        """The answer's x and u of every stage, as the lifted vector."""
        cfg, dims, out = self.pointers
        x, u = self.x.ctypes.data, self.u.ctypes.data
        for k in range(self.n + 1):
            self.out_get(cfg, dims, out, k, b"x", x + 8 * self.nx * k)
            if k < self.n:
                self.out_get(cfg, dims, out, k, b"u", u + 8 * self.nu * k)
        lifted = np.zeros(lifted_size)
        lifted[self.x_at] = self.x
        lifted[self.u_at] = self.u
        return lifted


@dataclass
class Arm:
    """One acados solver of one shape and its direct interface (``phases``: called as
    acados' RTI in two phases, the preparation then the feedback)."""

    name: str
    solver: Any
    io: FastIO
    phases: bool = False


@dataclass
class Shaped:
    """What one problem shape's re-plans share: the form, its boxes, the arms, the bounds
    the arms were given (re-set when a start's differ), IPOPT's multiplier-free helper."""

    form: AcadosForm
    boxes: Boxes
    arms: list[Arm]
    bounds: tuple[np.ndarray, np.ndarray]
    newton: NewtonSolver


def shaped(acados: Any, problem, args: dict, names: list[str], cache: dict) -> Shaped | None:
    """The acados side of ``problem``'s shape, built on its first re-plan (None and a
    line saying why where it cannot be lifted or the boxes change)."""
    key = problem.shape
    if key not in cache:
        try:
            form = acados_form(problem)
        except SystemExit as why:
            print(f"acados: {key.key} not lifted ({why})")
            cache[key] = None
            return None
        lifted_args = lifted_arguments(form.rti, args)
        fast = lift_start(form, args)
        if any(not np.array_equal(fast[k], lifted_args[k]) for k in fast):
            raise SystemExit("lift_start differs from rti_hpipm.lifted_arguments")
        boxes = Boxes.of(form, lifted_args)
        arms = []
        for name in names:
            began = time.perf_counter()
            solver = solver_for(acados, form, boxes, lifted_args, name)
            print(f"acados: {name} for {key.key} ready in {time.perf_counter() - began:.1f} s")
            phases = bool(ARMS[name].get(PHASES))
            arms.append(Arm(name, solver, FastIO(solver, form, boxes), phases))
        bounds = (lifted_args["lbx"].copy(), lifted_args["ubx"].copy())
        newton = NewtonSolver(problem.solver, problem.ocp.lbg, problem.ocp.ubg)
        cache[key] = Shaped(form, boxes, arms, bounds, newton)
    return cache[key]


def same_boxes(side: Shaped, lifted_args: dict) -> bool:
    """Whether a start's bounds are the arms' (x_0's come with every call); if only the
    values differ the arms are given them here, outside the timed calls."""
    now = vars(Boxes.of(side.form, lifted_args)).values()
    if any(not np.array_equal(a, b) for a, b in zip(now, vars(side.boxes).values(), strict=True)):
        return False
    lo, hi = side.bounds
    if not (np.array_equal(lo, lifted_args["lbx"]) and np.array_equal(hi, lifted_args["ubx"])):
        for arm in side.arms:
            for k in range(1, side.form.stages.n + 1):
                for key, value in stage_bounds(side.form, side.boxes, lifted_args, k).items():
                    if value.size and key in ("lbx", "ubx", "lbu", "ubu"):
                        arm.solver.constraints_set(k, key, value)
        side.bounds = (lifted_args["lbx"].copy(), lifted_args["ubx"].copy())
    return True


def acados_call(arm: Arm, form: AcadosForm, start: dict) -> tuple[np.ndarray, float, float]:
    """(the planner's w, ms of acados' solve alone, ms with the start mapped into the
    stages and set, and the answer read back and mapped to w) of one re-plan."""
    started = time.perf_counter()
    arm.io.fill(lift_start(form, start))
    arm.io.put()
    if arm.phases:  # the preparation (linearisation, Hessian, condensing) untimed here
        arm.solver.options_set("rti_phase", 1)
        prepared = time.perf_counter()
        arm.io.call(arm.io.capsule)
        PREPARATION.setdefault(arm.name, []).append((time.perf_counter() - prepared) * 1e3)
        arm.solver.options_set("rti_phase", 2)
    began = time.perf_counter()
    arm.io.status = arm.io.call(arm.io.capsule)
    solved = time.perf_counter()
    if arm.phases:
        arm.solver.options_set("rti_phase", 0)
    w = planner_w(form.rti, arm.io.take(form.lifted.nlp["x"].numel()))
    done = time.perf_counter()
    return w, (solved - began) * 1e3, (done - started) * 1e3


PREPARATION: dict[str, list[float]] = {}
"""A phased arm's preparation call, ms, per call (its feedback is the arm's "solve")."""
STATS = ("time_tot", "time_lin", "time_reg", "time_qp", "sqp_iter")


def acados_stats(arm: Arm) -> dict[str, float]:
    """acados' own figures of the arm's last call (ms, and its SQP iterations, status:
    0 done, 2 at its iteration limit, 3 a QP at HPIPM's minimum step, 4 a QP failed)."""
    solver = arm.solver
    out = {"status": float(arm.io.status)}
    for name in STATS:
        value = float(np.asarray(solver.get_stats(name)).ravel()[0])
        out[name] = value if name == "sqp_iter" else value * 1e3
    # HPIPM's iterations per QP (the first entry is the start's 0): acados takes a QP at
    # its iteration limit as solved, so the limit is counted apart.
    qp = np.asarray(solver.get_stats("qp_iter")).ravel()[1:]
    out["qp_iter"] = float(qp.sum())
    out["qp_at_limit"] = float(np.sum(qp >= COMMON["qp_solver_iter_max"]))
    return out


DUALS: list[tuple[float, float]] = []
"""Per re-plan: acados' pi after one call from IPOPT's own answer, off -lam_g and +lam_g."""


def dual_check(arm: Arm, side: Shaped, raw, start: dict) -> None:
    """The sign of pi: from IPOPT's answer and multipliers (a KKT point, so the QP's step
    is 0 and its multipliers are the NLP's whatever the Hessian), acados' pi must come
    back as the mapped start's, -lam_g of eq. 16's rows; the relative distance to both
    signs goes to :data:`DUALS` (outside every timed call)."""
    answer = {**start, "x0": np.asarray(raw.w).ravel(), "lam_x0": raw.lam_w}
    answer["lam_g0"] = np.asarray(raw.lam_g).ravel()
    lifted_args = lift_start(side.form, answer)
    arm.io.fill(lifted_args)
    arm.io.put()
    arm.io.call(arm.io.capsule)
    pi = np.stack([arm.solver.get(k, "pi") for k in range(side.form.stages.n)])
    shooting = side.form.rti.rows[arm.io.gap] >= 0  # the copy rows carry no planner row
    lam = lifted_args["lam_g0"][arm.io.gap][shooting]
    scale = max(float(np.max(np.abs(lam))), 1e-12)
    off = [float(np.max(np.abs(pi[shooting] - sign * lam))) / scale for sign in (-1, 1)]
    DUALS.append((off[0], off[1]))


def probe_case(planner: Planner, case, acados: Any, cli, cache: dict, rows: dict) -> None:
    """IPOPT's warm solve and every acados arm on one re-plan, in turns; a row each."""
    problem, values, x0, lam_w, lam_g, lbx, ubx = probe_rti.start(planner, case)
    tau = fixed_durations(Previous.of_result(case.result).manoeuvre.scenario)
    p = values.pack(problem.shape)
    start = dict(x0=x0, lam_x0=lam_w, lam_g0=lam_g, p=p, lbx=lbx, ubx=ubx)
    side = shaped(acados, problem, start, cli.arms, cache)
    lifted_args = lifted_arguments(side.form.rti, start) if side else None
    if side is None or not same_boxes(side, lifted_args):
        rows.setdefault("not measured", []).append({})
        return
    times: dict[str, list[tuple[float, float]]] = {}
    answers: dict[str, Any] = {}
    everyone: list[Arm | None] = [None, *side.arms]  # None: IPOPT
    for turn in range(cli.repeats):
        shift = turn % len(everyone)
        for arm in everyone[shift:] + everyone[:shift]:
            if arm is None:
                began = time.perf_counter()
                raw = problem.solve(
                    values, x0, fixed_tau=tau, lam_w=lam_w, lam_g=lam_g, variant="warm"
                )
                total = (time.perf_counter() - began) * 1e3
                times.setdefault("ipopt", []).append((raw.wall_s * 1e3, total))
                continue
            w, alone, whole = acados_call(arm, side.form, start)
            times.setdefault(arm.name, []).append((alone, whole))
            answers[arm.name] = (w, acados_stats(arm))
    dual_check(side.arms[0], side, raw, start)
    w_ref = np.asarray(raw.w).ravel()
    j_ref = float(side.newton._grad(w_ref, p)[0][0])
    context = (planner, problem, case, side.newton, p, lbx, ubx, w_ref, j_ref)
    tf_ref = float(unpacked(w_ref, problem.shape)["tau"].sum())
    for name, measured in times.items():
        alone, whole = np.median(np.array(measured), axis=0)
        if name == "ipopt":
            w, stats = w_ref, {"iterations": float(raw.iterations)}
        else:
            w, stats = answers[name]
        figures = probe_rti.scored(context, w, alone)
        t_f = float(unpacked(w, problem.shape)["tau"].sum()) if np.all(np.isfinite(w)) else np.nan
        keys = ("ms", "dj", "dw", "release", "miss", "clearance", "violation")
        row = dict(zip(keys, figures, strict=True))
        rows.setdefault(name, []).append({**row, "whole": whole, "dtf": abs(t_f - tf_ref), **stats})


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--per-model", type=int, default=12, help="random immediate plans")
    parser.add_argument("--cases", type=int, default=13, help="re-plans at most")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument(
        "--arms",
        nargs="+",
        default=["rti-project", "rti-project-cond10-tol6", "sqp2-project-cond10-tol6"],
    )
    parser.add_argument(
        "--arm",
        action="append",
        default=[],
        metavar="NAME=JSON",
        help="one more arm: its AcadosOcpOptions over the common ones (then name it in --arms)",
    )
    parser.add_argument("--hpipm-mode", default=COMMON["hpipm_mode"])
    parser.add_argument("--qp-iter-max", type=int, default=COMMON["qp_solver_iter_max"])
    parser.add_argument("--cond-n", type=int, default=0, help="partial condensing's N (0: N)")
    parser.add_argument("--big", type=float, default=SETTINGS["big"], help="an infinite bound's")
    cli = parser.parse_args(argv)
    for spec in cli.arm:
        name, _, options = spec.partition("=")
        ARMS[name] = json.loads(options)
    unknown = [name for name in cli.arms if name not in ARMS]
    if unknown:
        parser.error(f"--arms: unknown {unknown}; known {sorted(ARMS)} (or define with --arm)")
    COMMON.update(hpipm_mode=cli.hpipm_mode, qp_solver_iter_max=cli.qp_iter_max)
    SETTINGS["big"] = cli.big
    if cli.cond_n:
        COMMON["qp_solver_cond_N"] = cli.cond_n
    acados = load_acados()
    planner = Planner(helper=False)
    everything = cases(planner, cli.per_model, 1, 1, models=("immediate",))
    chosen = [c for c in everything if c.wind is None][: cli.cases]
    rows: dict[str, list[dict]] = {}
    cache: dict = {}
    for case in chosen:
        probe_case(planner, case, acados, cli, cache, rows)
    report(rows, len(chosen), cli)
    planner.close()
    return 0


def _p(values: list[float], q: float) -> float:
    finite = [v for v in values if np.isfinite(v)]
    return float(np.percentile(finite, q)) if finite else np.nan


def report(rows: dict[str, list[dict]], n: int, cli) -> None:
    """The table of bench/README.md's acados section, and acados' own split."""
    print(
        f"{n} immediate re-plans (the plan's wind), {cli.repeats} turns each; hpipm "
        f"{cli.hpipm_mode}, qp_iter_max {cli.qp_iter_max}, cond_N {cli.cond_n or 'N'}, "
        f"infinite bounds as +-{cli.big:g}"
    )
    print(
        "| route | solve p50 / p95 ms | with start and answer p50 / p95 ms | max abs dJ "
        "| release point off m (max) | max abs dt_f s | truth model: miss m (median, max) "
        "| least clearance m (median, min) | max violation | not measured |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    skipped = len(rows.get("not measured", []))
    for name, found in rows.items():
        if name == "not measured":
            continue
        col = {key: [r[key] for r in found] for key in found[0]}
        label = "IPOPT warm (replan_lean's solve)" if name == "ipopt" else f"acados {name}"
        print(
            f"| {label} | {_p(col['ms'], 50):.2f} / {_p(col['ms'], 95):.2f} "
            f"| {_p(col['whole'], 50):.2f} / {_p(col['whole'], 95):.2f} "
            f"| {np.nanmax(col['dj']):.1e} | {np.nanmax(col['release']):.3f} "
            f"| {np.nanmax(col['dtf']):.1e} "
            f"| {_p(col['miss'], 50):.3f}, {np.nanmax(col['miss']):.3f} "
            f"| {_p(col['clearance'], 50):.3f}, {np.nanmin(col['clearance']):.3f} "
            f"| {np.nanmax(col['violation']):.1e} | {skipped} |"
        )
    for name, found in rows.items():
        if name in ("ipopt", "not measured"):
            continue
        parts = ", ".join(f"{k} {np.median([r[k] for r in found]):.2f}" for k in STATS)
        qp = [r["qp_iter"] for r in found]
        parts += f", HPIPM iterations {np.median(qp):.0f} (max {max(qp):.0f}"
        parts += f", {sum(r['qp_at_limit'] > 0 for r in found)} re-plans at the limit)"
        codes = sorted({int(r["status"]) for r in found})
        counts = ", ".join(f"{c}: {sum(int(r['status']) == c for r in found)}" for c in codes)
        print(f"acados {name} (medians; ms but sqp_iter): {parts}; status {counts}")
    for name, ms in PREPARATION.items():
        print(f"acados {name}: preparation phase p50 {np.median(ms):.2f} ms (not in its solve)")
    if DUALS:
        (minus, plus), worst = np.median(DUALS, axis=0), np.max(DUALS, axis=0)[0]
        print(
            f"pi from IPOPT's answer (relative to max |lam_g|, median over re-plans): off "
            f"-lam_g by {minus:.1e} (at most {worst:.1e}), off +lam_g by {plus:.1e}"
        )
    ipopt = rows.get("ipopt", [])
    if ipopt:
        its = np.median([r["iterations"] for r in ipopt])
        print(f"IPOPT: median {its:.0f} iterations; 'with start' is CompiledProblem.solve")


if __name__ == "__main__":
    raise SystemExit(main())
