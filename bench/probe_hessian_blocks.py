"""Probe: the Lagrangian's Hessian as per-interval blocks, against CasADi's expanded one.

Not part of ``make bench``: a measurement to build on (bench/README.md, eighth
session). CasADi generates ``nlp_hess_l`` of the planner's SX problem as one
straight-line C function: 52 thousand instructions, 0.6 MB of machine code on
the sweep mesh, more than the 2 MB L2 of a core holds next to IPOPT and MUMPS.
Evaluated alone in a loop it takes 16 us; inside IPOPT, 70-100 us.

Here the same Hessian is the sum of one small SX function per shooting
interval (the second derivatives of lambda_k . F(X_k, U_k, tau) of eq. 16,
an 8 x 8 block) mapped over the intervals, scattered into CasADi's own
sparsity, plus the ballistic rows' few terms. The library is otherwise
CasADi's (the same ``nlp_*`` names, which ``nlpsol`` loads from it), so IPOPT
runs the same algorithm on the same numbers. Immediate release, heading fixed,
one random scenario of seed 1.

    .venv/bin/python -m bench.probe_hessian_blocks [--full]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np

from bench.scenarios import random_scenarios
from planner.constants import GRAVITY_MPS2
from planner.drop_planner import scenario_values, shape_for, sweep_nodes
from planner.dynamics import rk4_step, state_derivative
from planner.environment import in_plane, in_plane_thrust_limit, unit_vector
from planner.guess import envelope_guess
from planner.ocp import PARAMETERS, DropProblem, pack_parameters
from planner.scenario import Scenario

UPPER = [(a, b) for b in range(8) for a in range(b + 1)]
"""The upper triangle of a block, column by column: z = (X_k, U_k, tau of its stage)."""


def interval_block() -> ca.Function:
    """(z, lambda_k, mass, intervals in the stage, p) -> upper triangle of the
    Hessian of -lambda_k . F(z) (the dynamics row is X_k+1 - F)."""
    z = ca.SX.sym("z", 8)
    lam = ca.SX.sym("lam", 5)
    mass, count = ca.SX.sym("mass"), ca.SX.sym("count")
    p = ca.SX.sym("p", len(PARAMETERS))
    par = {name: p[i] for i, name in enumerate(PARAMETERS)}
    plane = in_plane(
        (par["wind_e"], par["wind_n"]),
        (par["grad_e"], par["grad_n"]),
        (par["heading_e"], par["heading_n"]),
    )
    thrust_max = in_plane_thrust_limit(par["f_usable"], par["k_drag"], plane.wind_across)

    def rhs(x):
        return state_derivative(
            x,
            z[5],
            z[6] * thrust_max,
            mass,
            par["k_drag"],
            par["k_theta"],
            plane.wind_along,
            plane.wind_vertical,
        )

    step = ca.vertcat(*rk4_step(rhs, [z[i] for i in range(5)], z[7] / count))
    hessian = ca.hessian(-ca.dot(lam, step), z)[0]
    return ca.Function(
        "interval_block", [z, lam, mass, count, p], [ca.vertcat(*(hessian[a, b] for a, b in UPPER))]
    )


def blocked_hessian(problem: DropProblem, reference: ca.Function) -> ca.Function:
    """``nlp_hess_l`` of ``problem`` (immediate, fixed heading) from interval blocks,
    with ``reference``'s inputs, outputs and sparsity."""
    shape, layout = problem.shape, problem.layout
    n = shape.intervals
    sparsity = reference.sparsity_out(0)
    states = np.arange(layout.slice("X").start, layout.slice("X").stop).reshape(n + 1, 5)
    controls = np.arange(layout.slice("U").start, layout.slice("U").stop).reshape(n, 2)
    tau, t_ff = layout.slice("tau").start, layout.slice("t_ff").start
    dynamics = problem.g_slices["dynamics"].start
    ballistic = problem.g_slices["ballistic"].start
    z_index, lam_index, stage_of, counts = [], [], [], []
    for stage, (name, count) in enumerate(shape.stages):
        for _ in range(count):
            k = len(z_index)
            z_index.append([*states[k], *controls[k], tau + stage])
            lam_index.append(list(range(dynamics + 5 * k, dynamics + 5 * k + 5)))
            stage_of.append(name)
            counts.append(count)
    z_index, lam_index = np.array(z_index).T, np.array(lam_index).T

    x = ca.MX.sym("x", layout.size)
    p = ca.MX.sym("p", len(PARAMETERS))
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", problem.n_constraints)
    par = {name: p[i] for i, name in enumerate(PARAMETERS)}
    masses = ca.horzcat(
        *(par["m_uav"] + (par["m_pyld"] if s == "approach" else 0) for s in stage_of)
    )
    blocks = interval_block().map(n, "serial")(
        ca.reshape(x[z_index.ravel(order="F").tolist()], 8, n),
        ca.reshape(lam_g[lam_index.ravel(order="F").tolist()], 5, n),
        masses,
        ca.DM(counts).T,
        p,
    )
    # The ballistic rows: v_x t_ff and v_z t_ff - g t_ff^2 / 2 at the release node.
    release = states[shape.release_node]
    rest = ca.vertcat(lam_g[ballistic], lam_g[ballistic + 1], -GRAVITY_MPS2 * lam_g[ballistic + 1])
    rest_at = [(release[1], t_ff), (release[3], t_ff), (t_ff, t_ff)]
    # One constant 0/1 matrix adds every block entry into its nonzero of the Hessian.
    rows, cols = [], []
    for k in range(n):
        for e, (a, b) in enumerate(UPPER):
            i, j = sorted((int(z_index[a, k]), int(z_index[b, k])))
            position = sparsity.get_nz(i, j)
            if position >= 0:  # else structurally zero in CasADi's Hessian too
                rows.append(position)
                cols.append(len(UPPER) * k + e)
    for e, (i, j) in enumerate(rest_at):
        rows.append(sparsity.get_nz(*sorted((int(i), int(j)))))
        cols.append(len(UPPER) * n + e)
    scatter = ca.DM(ca.Sparsity.triplet(sparsity.nnz(), len(UPPER) * n + 3, rows, cols), 1.0)
    values = ca.mtimes(scatter, ca.vertcat(ca.vec(blocks), rest))
    return ca.Function(
        "nlp_hess_l",
        [x, p, lam_f, lam_g],
        [ca.MX(sparsity, values)],
        reference.name_in(),
        reference.name_out(),
    )


def library(solver: ca.Function, hessian: ca.Function, directory: Path, tag: str) -> Path:
    """A solver library of ``solver``'s NLP functions with ``hessian`` as ``nlp_hess_l``."""
    source = directory / f"{tag}.c"
    cwd = os.getcwd()
    try:
        os.chdir(directory)
        generator = ca.CodeGenerator(source.name, {"with_header": False})
        generator.add(solver.oracle())
        for name in ("nlp_f", "nlp_g", "nlp_grad_f", "nlp_jac_g", "nlp_grad"):
            generator.add(solver.get_function(name))
        generator.add(hessian)
        generator.generate()
    finally:
        os.chdir(cwd)
    built = directory / f"{tag}.so"
    started = time.perf_counter()
    subprocess.run(
        ["gcc", "-O1", "-fPIC", "-shared", str(source), "-o", str(built), "-lm"], check=True
    )
    print(
        f"  {tag}: compiled in {time.perf_counter() - started:.1f} s, {built.stat().st_size} bytes"
    )
    return built


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="the full mesh, not the sweep's")
    parser.add_argument("--solves", type=int, default=40)
    args = parser.parse_args(argv)
    scenario = Scenario.from_dict(random_scenarios(1, "immediate", 1)[0])
    nodes = scenario.nodes if args.full else sweep_nodes(scenario.nodes)
    os.environ["FIREDROP_SOLVER_CACHE"] = tempfile.mkdtemp()  # the SX problem, not a library
    problem = DropProblem(shape_for(scenario, nodes, False))
    solver = ca.nlpsol("probe", "ipopt", problem._nlp, {"print_time": False})
    reference = solver.get_function("nlp_hess_l")
    blocked = blocked_hessian(problem, reference)
    print(
        f"{nodes}: Hessian {reference.sparsity_out(0).nnz()} nonzeros, CasADi's "
        f"{reference.n_instructions()} instructions, the block {interval_block().n_instructions()}"
        f" x {problem.shape.intervals} intervals"
    )
    rng = np.random.default_rng(0)
    p = pack_parameters(scenario_values(scenario, heading_xy=unit_vector(30.0)))
    worst = 0.0
    for _ in range(5):
        x = rng.normal(1.0, 0.5, problem.layout.size)
        lam = rng.normal(size=problem.n_constraints)
        a, b = reference(x, p, 1.0, lam), blocked(x, p, 1.0, lam)
        worst = max(worst, float(ca.mmax(ca.fabs(a - b)) / max(float(ca.mmax(ca.fabs(a))), 1.0)))
    print(f"  largest difference at random points: {worst:.1e} (relative)")
    directory = Path(tempfile.mkdtemp())
    options = {"ipopt": problem._ipopt, "print_time": False, "error_on_fail": False}
    solvers = {
        tag: ca.nlpsol(tag, "ipopt", str(library(solver, h, directory, tag)), options)
        for tag, h in (("casadi", reference), ("blocks", blocked))
    }
    values = scenario_values(scenario, heading_xy=unit_vector(0.0))
    lbx, ubx = problem.bounds(values)
    inputs = {
        "x0": np.clip(envelope_guess(problem, values, unit_vector(0.0)), lbx, ubx),
        "p": pack_parameters(values),
        "lbx": lbx,
        "ubx": ubx,
        "lbg": problem.lbg,
        "ubg": problem.ubg,
    }
    wall = {tag: [] for tag in solvers}
    hessian = {tag: [] for tag in solvers}
    result = {}
    for _ in range(args.solves):  # interleaved, so machine noise hits both alike
        for tag, s in solvers.items():
            started = time.perf_counter()
            result[tag] = s(**inputs)
            wall[tag].append(time.perf_counter() - started)
            stats = s.stats()
            hessian[tag].append(stats["t_wall_nlp_hess_l"] / max(stats["n_call_nlp_hess_l"], 1))
    print("| Hessian | solve p50 ms | Hessian in IPOPT p50 us | iterations | cost |")
    print("|---|---:|---:|---:|---:|")
    for tag, s in solvers.items():
        stats = s.stats()
        print(
            f"| {tag} | {np.median(wall[tag]) * 1e3:.2f} | {np.median(hessian[tag]) * 1e6:.1f} "
            f"| {stats['iter_count']} | {float(result[tag]['f']):.10f} |"
        )
    ratio = np.median(wall["blocks"]) / np.median(wall["casadi"])
    print(f"solve time, blocks / CasADi's: {ratio:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
