"""Probe: real-time iterations for a warm re-plan, against IPOPT's warm solve.

From each re-plan's warm start (the shifted guess and moved multipliers of
:mod:`planner.replan.warm`): ``--steps`` active-set Newton steps of
:mod:`planner.compiled.newton` (one banded KKT solve each, taken whatever they reach);
with ``--hpipm`` ``--hpipm-iterations`` SQP steps of CasADi's ``sqpmethod`` with the
HPIPM QP on the stage-wise lift (:mod:`bench.replan.rti_hpipm`; the exact Hessian
convexified as ``--hpipm`` says, no line search; ``--hpipm-jit`` compiles the lift's
functions); and with ``--qpsols`` one SQP iteration of ``sqpmethod`` on the planner's
own NLP (on CasADi's VM: the compiled library holds IPOPT's functions only). Printed per
route: ms (p50 / p95 / max over re-plans of the median of ``--repeats``), J, the solution
and the release point (eq. 16's X at k_rel) against IPOPT's, the answer re-flown in the
truth model (miss, least clearance), the largest constraint violation, and the re-plans
the route could not answer.

    .venv/bin/python -m bench.replan.probe_rti [--per-model 4] [--steps 1 2 3] [--qpsols osqp]
        [--models immediate] [--hpipm eigen-clip regularize] [--hpipm-iterations 1 2 3]
        [--hpipm-jit]
"""

from __future__ import annotations

import argparse
import time

import casadi as ca
import numpy as np

import schemas
from bench.replan import rti_hpipm
from bench.replan.bench_replan import cases
from planner import Planner
from planner.compiled.newton import NewtonSolver, _held
from planner.model.scenario import ReplanInputs
from planner.ocp.values import fixed_durations, scenario_values
from planner.replan.previous import Previous, state_in_plane, time_along, unpacked
from planner.replan.warm import multipliers, shifted_guess
from planner.report.manoeuvre import Manoeuvre
from planner.report.verify import verify

HPIPM_CACHE: dict = {}  # problem shape -> its stage-wise lift and solvers (rti_hpipm)
HPIPM_SPLIT: dict[str, list[dict[str, float]]] = {}  # arm -> sqpmethod's t_wall_* per re-plan
QP_OPTIONS = {
    "qrqp": {"print_iter": False, "print_header": False, "print_info": False},
    "osqp": {"osqp": {"verbose": False, "eps_abs": 1e-6, "eps_rel": 1e-6}},
    "qpoases": {"printLevel": "none"},
}


def rti_solver(problem, qpsol: str, iterations: int) -> ca.Function:
    """sqpmethod of the problem's NLP (its library when compiled), ``iterations`` SQP steps."""
    qp_options = {"error_on_fail": False, **QP_OPTIONS[qpsol]}
    options = rti_hpipm.sqp_steps(qpsol, qp_options, iterations)
    # On CasADi's VM: the compiled library holds IPOPT's functions, not sqpmethod's.
    return ca.nlpsol(f"rti_{qpsol}", "sqpmethod", problem.ocp.nlp, options)


def vm_ipopt(problem) -> ca.Function:
    """IPOPT's warm solver of today on the VM, the RTI's like-for-like baseline."""
    options = {"print_time": False, "calc_lam_p": False, "ipopt": problem._variant_options["warm"]}
    return ca.nlpsol("vm_warm", "ipopt", problem.ocp.nlp, options)


def start(planner: Planner, case):
    """The warm start of ``case``'s re-plan: problem, values, guess, multipliers, bounds."""
    basis = Previous.of_result(case.result)
    old = basis.manoeuvre
    asked = ReplanInputs.from_request(schemas.ReplanRequest(state=case.state))
    current = state_in_plane(asked.state, old.heading_xy)
    t_now = time_along(basis, current)
    scenario = old.scenario
    values = scenario_values(scenario, heading_xy=old.heading_xy, start_state=current)
    problem = planner.problem(old.shape)
    guess = shifted_guess(problem, old, current, t_now, values)
    lam_w, lam_g = multipliers(basis, problem, old, t_now)
    lbx, ubx = problem.bounds(values, fixed_durations(scenario))
    return problem, values, np.clip(guess, lbx, ubx), lam_w, lam_g, lbx, ubx


def regularised(solver: NewtonSolver, values: np.ndarray, held_g, delta: float) -> np.ndarray:
    """The KKT entries with ``delta`` on the Hessian's diagonal and ``-delta`` on the held
    constraints' (a primal-dual regularisation: the matrix of a degenerate active set is
    no longer singular; the step moves O(delta) off Newton's)."""
    if delta == 0.0:
        return values
    rows, cols = (np.asarray(v) for v in solver._hess.function.sparsity_out(0).get_triplet())
    values = values.copy()
    values[np.flatnonzero(rows == cols)] += delta
    n_h, n_j = rows.size + solver._mirror.size, solver._jr.size
    held = n_h + 2 * n_j + 2 * solver.n  # the held rows' diagonal block: held_g - 1
    values[held : held + solver.m] -= delta * held_g
    return values


def newton_rti(
    solver: NewtonSolver, w, p, lbx, ubx, lam_w, lam_g, steps: int, delta: float = 0.0
) -> np.ndarray:
    """``steps`` active-set Newton steps of :mod:`planner.compiled.newton` (one banded KKT
    solve each, the active set of the start; :func:`regularised` by ``delta``), taken
    whatever they reach: the real-time iteration on the structured Newton step."""
    n, m = solver.n, solver.m
    w, lam_x, lam_g = (np.array(v, dtype=float) for v in (w, lam_w, lam_g))
    for _ in range(steps):
        _, gradient = (a.copy() for a in solver._grad(w, p))
        g, jacobian = (a.copy() for a in solver._jac(w, p))
        held_g, target_g, _ = _held(g, lam_g, solver.lbg, solver.ubg)
        held_x, target_x, _ = _held(w, lam_x, lbx, ubx)
        (hessian,) = solver._hess(w, p, 1.0, lam_g)
        rhs = np.concatenate([-gradient, held_g * (target_g - g), held_x * (target_x - w)])
        values = solver._values(hessian, jacobian, held_g, held_x)
        z = solver.pattern.solve(regularised(solver, values, held_g, delta), rhs)
        if z is None:
            raise RuntimeError("singular KKT matrix")
        w, lam_g, lam_x = w + z[:n], z[n : n + m], z[n + m :]
    return w


def flown(planner: Planner, problem, case, w: np.ndarray) -> tuple[float, float]:
    """(miss m, least clearance m) of solution ``w`` re-flown in the truth model (inf and
    -inf when it cannot be flown)."""
    old = Previous.of_result(case.result).manoeuvre
    parts = unpacked(np.asarray(w, dtype=float), problem.shape)
    plan = Manoeuvre.from_parts(old.scenario, problem.shape, parts, old.heading_xy)
    try:
        checked = verify(plan, planner._flights)
    except ValueError:  # no flight at all (a stage of negative or endless duration)
        return np.inf, -np.inf
    return checked.miss_distance_m, checked.min_clearance_m


def timed(repeats: int, function, *args, **kwargs):
    """(median ms over ``repeats`` calls, the last answer) of ``function(*args, **kwargs)``."""
    ms, out = [], None
    for _ in range(repeats):
        started = time.perf_counter()
        out = function(*args, **kwargs)
        ms.append((time.perf_counter() - started) * 1e3)
    return float(np.median(ms)), out


def scored(context, w: np.ndarray, ms: float) -> tuple[float, ...]:
    """(ms, |dJ|, max |dw|, release point's distance m, miss m, least clearance m, largest
    violation) of answer ``w`` against IPOPT's (``context``: planner, problem, case, newton,
    p, lbx, ubx, w_ref, j_ref); NaNs where ``w`` left the functions' domain."""
    planner, problem, case, newton, p, lbx, ubx, w_ref, j_ref = context
    if not np.all(np.isfinite(w)):
        return (np.nan,) * 7
    j = float(newton._grad(w, p)[0][0])
    g = newton._jac(w, p)[0].copy()
    violation = max(
        float(np.max(np.maximum(problem.ocp.lbg - g, g - problem.ocp.ubg))),
        float(np.max(np.maximum(lbx - w, w - ubx))),
    )
    k = problem.shape.release_node
    at, at_ref = (unpacked(v, problem.shape)["X"][k, [0, 2]] for v in (w, w_ref))
    release = float(np.hypot(*(at - at_ref)))
    miss, clearance = flown(planner, problem, case, w)
    dw = float(np.max(np.abs(w - w_ref)))
    return (ms, abs(j - j_ref), dw, release, miss, clearance, violation)


def probe_case(planner: Planner, case, args, rows: dict[str, list[tuple[float, ...]]]) -> None:
    """Every route on one re-plan; a row of figures per route into ``rows``."""
    problem, values, x0, lam_w, lam_g, lbx, ubx = start(planner, case)
    p = values.pack(problem.shape)
    bounds = dict(x0=x0, lam_x0=lam_w, lam_g0=lam_g, p=p, lbx=lbx, ubx=ubx)
    bounds.update(lbg=problem.ocp.lbg, ubg=problem.ocp.ubg)
    ms, ref = timed(args.repeats, problem.warm_solver, **bounds)
    w_ref = np.asarray(ref["x"]).ravel()
    newton = NewtonSolver(problem.solver, problem.ocp.lbg, problem.ocp.ubg)
    j_ref = float(newton._grad(w_ref, p)[0][0])
    context = (planner, problem, case, newton, p, lbx, ubx, w_ref, j_ref)
    rows.setdefault("IPOPT warm (today)", []).append(scored(context, w_ref, ms))
    for steps, delta in [(s, d) for d in args.deltas for s in args.steps]:
        name = f"Newton RTI, {steps} step(s), banded KKT, regularised {delta:g}"
        try:
            ms, w = timed(
                args.repeats, newton_rti, newton, x0, p, lbx, ubx, lam_w, lam_g, steps, delta
            )
        except RuntimeError:
            w = np.full_like(x0, np.nan)
        rows.setdefault(name, []).append(scored(context, w, ms))
    hpipm_arms(args, context, bounds, rows)
    for qpsol in args.qpsols:
        ms, out = timed(1, rti_solver(problem, qpsol, 1), **bounds)
        dj = abs(float(out["f"]) - float(ref["f"]))
        dw = float(np.max(np.abs(np.asarray(out["x"]).ravel() - w_ref)))
        rows.setdefault(f"sqpmethod 1 it, {qpsol} (VM)", []).append(
            (ms, dj, dw, np.nan, np.nan, np.nan, np.nan)
        )


def hpipm_arms(args, context, bounds: dict, rows: dict[str, list[tuple[float, ...]]]) -> None:
    """sqpmethod + HPIPM on the stage-wise lift (:mod:`bench.replan.rti_hpipm`), every
    ``--hpipm`` convexification at every ``--hpipm-iterations``; the solver's call alone
    is timed (the lift's start and answer maps are numpy gathers)."""
    problem = context[1]
    for convexify, iterations in [(c, i) for c in args.hpipm for i in args.hpipm_iterations]:
        name = f"sqpmethod {iterations} it + HPIPM, convexify {convexify}"
        name += f", {args.hpipm_mode} {args.hpipm_iter_max}"
        name += ", jit -O1" if args.hpipm_jit else " (VM)"
        rti = rti_hpipm.lifted(problem, HPIPM_CACHE)
        if rti is None:
            rows.setdefault(name, []).append((np.nan,) * 7)
            continue
        solver = rti_hpipm.solver(rti, convexify, args.hpipm_jit)
        arguments = rti_hpipm.lifted_arguments(rti, bounds)
        ms, out = timed(args.repeats, rti_hpipm.steps, solver, arguments, iterations)
        rows.setdefault(name, []).append(scored(context, rti_hpipm.planner_w(rti, out["x"]), ms))
        walls = {k[7:]: v * 1e3 for k, v in solver.stats().items() if k.startswith("t_wall_")}
        HPIPM_SPLIT.setdefault(name, []).append(walls)


def print_split() -> None:
    """Where an HPIPM arm's call goes: sqpmethod's own wall-time statistics (median ms
    over re-plans of the last call) per function, the QP's among them."""
    for name, walls in HPIPM_SPLIT.items():
        keys = sorted({k for w in walls for k in w})
        parts = ", ".join(f"{k} {np.median([w.get(k, np.nan) for w in walls]):.2f}" for k in keys)
        print(f"{name}: {parts}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--per-model", type=int, default=2)
    parser.add_argument("--models", nargs="+", default=["immediate", "pump", "bucket"])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--qpsols", nargs="*", default=[], help="sqpmethod's (slow: minutes)")
    parser.add_argument("--steps", nargs="*", type=int, default=[1, 2])
    parser.add_argument("--cases", type=int, default=12)
    parser.add_argument("--deltas", nargs="*", type=float, default=[0.0, 1e-8])
    parser.add_argument(
        "--hpipm",
        nargs="*",
        default=[],
        choices=("none", "regularize", "eigen-clip", "eigen-reflect"),
        help="sqpmethod + HPIPM on the stage-wise lift, these convexify_strategy values",
    )
    parser.add_argument("--hpipm-iterations", nargs="+", type=int, default=[1])
    parser.add_argument(
        "--hpipm-jit", action="store_true", help="compile the lift's functions (-O1)"
    )
    parser.add_argument(
        "--hpipm-mode", default="robust", choices=("speed_abs", "speed", "balance", "robust")
    )
    parser.add_argument("--hpipm-iter-max", type=int, default=100, help="HPIPM's IPM iterations")
    args = parser.parse_args(argv)
    rti_hpipm.HPIPM_OPTIONS.update(mode=args.hpipm_mode, iter_max=args.hpipm_iter_max)
    planner = Planner(helper=False)
    all_cases = cases(planner, args.per_model, 1, 1, models=tuple(args.models))
    all_cases = [c for c in all_cases if c.wind is None][: args.cases]
    rows: dict[str, list[tuple[float, ...]]] = {}
    for case in all_cases:
        probe_case(planner, case, args, rows)
    report(rows, len(all_cases))
    print_split()
    planner.close()
    return 0


def report(rows: dict[str, list[tuple[float, ...]]], n: int) -> None:
    print(f"{n} re-plans (the plan's wind); answers against IPOPT's warm solve")
    print(
        "| route | p50 / p95 / max ms | max abs dJ | max abs dw | release point off m (max) "
        "| truth model: miss m (median, max) | least clearance m (median, min) "
        "| max violation | failed (not lifted, singular, non-finite) |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name, r in rows.items():
        ok = np.array([x for x in r if np.isfinite(x[0])])
        if ok.size == 0:
            print(f"| {name} | - | - | - | - | - | - | - | {len(r)} |")
            continue
        ms, dj, dw, release, miss, clear, viol = ok.T
        print(
            f"| {name} | {np.median(ms):.2f} / {np.percentile(ms, 95):.2f} / {ms.max():.2f} "
            f"| {dj.max():.1e} | {dw.max():.1e} | {np.nanmax(release):.3f} "
            f"| {np.nanmedian(miss):.3f}, {np.nanmax(miss):.3f} "
            f"| {np.nanmedian(clear):.3f}, {np.nanmin(clear):.3f} | {np.nanmax(viol):.1e} "
            f"| {len(r) - len(ok)} |"
        )


if __name__ == "__main__":
    raise SystemExit(main())
