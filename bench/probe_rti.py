"""Probe: one SQP iteration (real-time iteration) per warm re-plan, on CasADi's sqpmethod.

From each re-plan's warm start (the shifted guess and moved multipliers of
:mod:`planner.replan.warm`), ``sqpmethod`` with ``max_iter`` 1 (one QP, the previous
solution's exact Hessian, no line search) against today's IPOPT warm solve of the same
problem: ms per solve (median of ``--repeats``), J and the release point's difference,
per QP solver. On the compiled library where the cache has it.

    .venv/bin/python -m bench.probe_rti [--per-model 2] [--qpsols qrqp osqp qpoases]
"""

from __future__ import annotations

import argparse
import time

import casadi as ca
import numpy as np

import schemas
from bench.bench_replan import cases
from planner import Planner
from planner.model.scenario import ReplanInputs
from planner.ocp.values import fixed_durations, scenario_values
from planner.replan.previous import Previous, state_in_plane, time_along
from planner.replan.warm import multipliers, shifted_guess

QP_OPTIONS = {
    "qrqp": {"print_iter": False, "print_header": False, "print_info": False},
    "osqp": {"osqp": {"verbose": False, "eps_abs": 1e-6, "eps_rel": 1e-6}},
    "qpoases": {"printLevel": "none"},
}


def rti_solver(problem, qpsol: str, iterations: int) -> ca.Function:
    """sqpmethod of the problem's NLP (its library when compiled), ``iterations`` SQP steps."""
    options = {
        "qpsol": qpsol,
        "qpsol_options": {"error_on_fail": False, **QP_OPTIONS[qpsol]},
        "max_iter": iterations,
        "max_iter_ls": 0,
        "print_header": False,
        "print_iteration": False,
        "print_status": False,
        "print_time": False,
        "error_on_fail": False,
        "calc_lam_p": False,
    }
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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--per-model", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--qpsols", nargs="+", default=["qrqp", "osqp", "qpoases"])
    parser.add_argument("--iterations", type=int, default=1)
    parser.add_argument("--cases", type=int, default=4)
    args = parser.parse_args(argv)
    planner = Planner(helper=False)
    all_cases = [c for c in cases(planner, args.per_model, 1, 1) if c.wind is None]
    all_cases = all_cases[: args.cases]
    rows: dict[str, list[tuple[float, float, float]]] = {}
    for case in all_cases:
        problem, values, x0, lam_w, lam_g, lbx, ubx = start(planner, case)
        p = values.pack(problem.shape)
        kwargs = dict(x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=problem.ocp.lbg, ubg=problem.ocp.ubg)
        ref = None
        for name, warm in (
            ("ipopt (today, compiled)", problem.warm_solver),
            ("ipopt (VM)", vm_ipopt(problem)),
        ):
            ipopt_ms = []
            for _ in range(args.repeats):
                t = time.perf_counter()
                out = warm(**kwargs, lam_x0=lam_w, lam_g0=lam_g)
                ipopt_ms.append((time.perf_counter() - t) * 1e3)
            ref = ref or out
            rows.setdefault(name, []).append((float(np.median(ipopt_ms)), 0.0, 0.0))
        for qpsol in args.qpsols:
            built = time.perf_counter()
            solver = rti_solver(problem, qpsol, args.iterations)
            print(f"{qpsol}: built in {time.perf_counter() - built:.1f} s", flush=True)
            ms, out = [], None
            for _ in range(args.repeats):
                t = time.perf_counter()
                out = solver(**kwargs, lam_x0=lam_w, lam_g0=lam_g)
                ms.append((time.perf_counter() - t) * 1e3)
            print(f"{qpsol}: {ms} ms, {solver.stats().get('return_status')}", flush=True)
            dj = abs(float(out["f"]) - float(ref["f"]))
            dw = float(np.max(np.abs(np.asarray(out["x"]) - np.asarray(ref["x"]))))
            rows.setdefault(f"sqpmethod {args.iterations} it, {qpsol}", []).append(
                (float(np.median(ms)), dj, dw)
            )
    compiled = sum(1 for _, q in planner.problems.items() if q.library)
    print(f"{len(all_cases)} re-plans; problems on compiled libraries: {compiled}")
    print("| route | p50 ms | max ms | max |dJ| vs IPOPT | max |dw| vs IPOPT |")
    print("|---|---:|---:|---:|---:|")
    for name, r in rows.items():
        ms = [x[0] for x in r]
        print(
            f"| {name} | {np.median(ms):.2f} | {max(ms):.2f} | {max(x[1] for x in r):.1e} "
            f"| {max(x[2] for x in r):.1e} |"
        )
    planner.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
