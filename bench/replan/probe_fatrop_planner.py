"""Probe: fatrop against IPOPT on the planner's own NLP, lifted into stage-wise form.

Not part of ``make bench``. bench.replan.probe_fatrop measures fatrop on a hand-written
model of the paper's drop; this probe lifts the planner's own
:class:`~planner.ocp.problem.DropProblem` instead, so that both solvers see the same
problem:

- the stage of node k holds x_k = (X[k], the release model's node variables that an
  interval closes at k, a copy G_k of every other variable: the stage durations, the
  fall time, the heading, ...) and u_k = U[k];
- its rows are the intervals' shooting rows (identity in x_{k+1}, eq. 16), G_{k+1} =
  G_k, then every other row of g that touches node k alone (and the copies);
- the cost takes the copies of the last stage (it is linear in them, so the
  Lagrangian's Hessian keeps the stages apart).

A row that couples two nodes other than through eq. 16 (the pump's and the bucket's
centroid aim, ``aim_centroid``) would need an accumulator state: the probe says so
and stops. It captures the library's starts as bench.replan.probe_start_options does, solves
each with the planner's own IPOPT (its compiled library) and with fatrop (the lifted
functions compiled by CasADi's jit, ``-O1``), the two taking turns, and prints p50
times, iterations and the largest change of the cost.

    .venv/bin/python -m bench.replan.probe_fatrop_planner [--model immediate] [--plans 6]
        [--repeats 3] [--no-jit]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from bench.replan.probe_start_options import Start, captured_starts, solve_once
from planner.ocp.layout import N_CONTROLS, N_STATES
from planner.ocp.problem import DropProblem
from planner.ocp.shooting import ShootingInterval


@dataclass
class Lifted:
    """The stage-wise NLP, its fatrop structure and the map from the planner's w."""

    nlp: dict
    structure: dict
    lbg: np.ndarray
    ubg: np.ndarray
    positions: list[list[int]]  # old w index -> its positions in the lifted vector
    bound_at: list[int]  # old w index -> the lifted position that carries its bounds


def _node_of(interval: ShootingInterval) -> int:
    """The node k an interval starts from: its z starts with X[k], and X starts w."""
    return interval.variables[0] // N_STATES


def _stage_of_variables(ocp: DropProblem) -> dict[int, int]:
    """Each node variable's node: X, U and the node variables an interval closes."""
    lay, n = ocp.layout, sum(count for _, count in ocp.shape.stages)
    x, u = lay.slice("X").start, lay.slice("U").start
    node = {x + N_STATES * k + i: k for k in range(n + 1) for i in range(N_STATES)}
    node.update({u + N_CONTROLS * k + i: k for k in range(n) for i in range(N_CONTROLS)})
    for interval in ocp.intervals:
        node.update({v: _node_of(interval) + 1 for v in interval.following})
    return node


def _rows_by_stage(
    ocp: DropProblem, node: dict[int, int], states: dict[int, list[int]]
) -> tuple[dict[int, list[int]], dict[int, list[int]]]:
    """The rows of g by stage: the shooting rows that close x_{k+1} (in its order), and
    every other row at the one node it touches (stage 0 for rows of copies only)."""
    n = len(states) - 1
    g, w = ocp.nlp["g"], ocp.nlp["x"]
    jac = ca.jacobian(g, w).sparsity()
    touches: list[set[int]] = [set() for _ in range(g.numel())]
    for col in range(w.numel()):
        for row in jac.row()[jac.colind()[col] : jac.colind()[col + 1]]:
            touches[row].add(col)
    gap_rows: dict[int, list[int]] = {k: [] for k in range(n)}
    shooting: set[int] = set()
    for interval in ocp.intervals:
        k = _node_of(interval)
        by_following = dict(zip(interval.following, interval.rows, strict=True))
        gap_rows[k] = [by_following[i] for i in states[k + 1]]
        shooting.update(interval.rows)
    path_rows: dict[int, list[int]] = {k: [] for k in range(n + 1)}
    for row in range(g.numel()):
        if row in shooting:
            continue
        nodes = {node[v] for v in touches[row] if v in node}
        if len(nodes) > 1:
            raise SystemExit(f"row {row} couples nodes {sorted(nodes)}: needs an accumulator")
        path_rows[nodes.pop() if nodes else 0].append(row)
    return gap_rows, path_rows


def lift(ocp: DropProblem) -> Lifted:
    """The planner's NLP in fatrop's stage-wise order (see the module's docstring)."""
    if ocp.shape.failsafe:
        raise SystemExit("the stuck-payload branch is not lifted by this probe")
    n = sum(count for _, count in ocp.shape.stages)
    w, g = ocp.nlp["x"], ocp.nlp["g"]
    node = _stage_of_variables(ocp)
    size = w.numel()
    is_control = set(range(ocp.layout.slice("U").start, ocp.layout.slice("U").stop))
    states = {
        k: [i for i in sorted(node) if node[i] == k and i not in is_control] for k in range(n + 1)
    }
    controls = {k: [i for i in sorted(is_control) if node[i] == k] for k in range(n + 1)}
    globals_ = [i for i in range(size) if i not in node]
    # New symbols: x_k = (states, copies of the globals), u_k = controls.
    new_x = {k: ca.SX.sym(f"x{k}", len(states[k]) + len(globals_)) for k in range(n + 1)}
    new_u = {k: ca.SX.sym(f"u{k}", len(controls[k])) for k in range(n + 1)}
    sym_of: dict[int, ca.SX] = {}
    for k in range(n + 1):
        sym_of.update({i: new_x[k][j] for j, i in enumerate(states[k])})
        sym_of.update({i: new_u[k][j] for j, i in enumerate(controls[k])})

    def copies(k: int) -> dict[int, ca.SX]:
        return {i: new_x[k][len(states[k]) + j] for j, i in enumerate(globals_)}

    def substituted(expressions: list, k: int) -> list:
        """The expressions in stage k's symbols (the globals as its copies), at once."""
        if not expressions:
            return []
        table = {**sym_of, **copies(k)}
        out = ca.substitute(
            ca.vertcat(*expressions), w, ca.vertcat(*[table[i] for i in range(size)])
        )
        return [out[i] for i in range(out.numel())]

    gap_rows, path_rows = _rows_by_stage(ocp, node, states)
    rows, lbg, ubg, ng = [], [], [], []
    for k in range(n + 1):
        if k < n:
            rows += substituted([g[r] for r in gap_rows[k]], k)
            rows += [copies(k + 1)[i] - copies(k)[i] for i in globals_]
            lbg += [0.0] * (len(gap_rows[k]) + len(globals_))
            ubg += [0.0] * (len(gap_rows[k]) + len(globals_))
        rows += substituted([g[r] for r in path_rows[k]], k)
        lbg += [float(ocp.lbg[r]) for r in path_rows[k]]
        ubg += [float(ocp.ubg[r]) for r in path_rows[k]]
        ng.append(len(path_rows[k]))
    variables, positions = [], [[] for _ in range(size)]
    bound_at = [0] * size
    offset = 0
    for k in range(n + 1):
        for j, i in enumerate(states[k]):
            positions[i].append(offset + j)
            bound_at[i] = offset + j
        for j, i in enumerate(globals_):
            positions[i].append(offset + len(states[k]) + j)
            if k == 0:
                bound_at[i] = offset + len(states[k]) + j
        offset += new_x[k].numel()
        for j, i in enumerate(controls[k]):
            positions[i].append(offset + j)
            bound_at[i] = offset + j
        offset += new_u[k].numel()
        variables += [new_x[k], new_u[k]]
    nlp = {
        "x": ca.vertcat(*variables),
        "p": ocp.nlp["p"],
        "g": ca.vertcat(*rows),
        "f": substituted([ocp.nlp["f"]], n)[0],
    }
    structure = {
        "N": n,
        "nx": [new_x[k].numel() for k in range(n + 1)],
        "nu": [new_u[k].numel() for k in range(n + 1)],
        "ng": ng,
    }
    return Lifted(nlp, structure, np.array(lbg), np.array(ubg), positions, bound_at)


def lifted_start(lifted: Lifted, start: Start) -> dict:
    """The solver's arguments for ``start`` in the lifted order."""
    lbx, ubx = start.problem.ocp.bounds(start.values, start.fixed_tau)
    guess = np.clip(start.guess, lbx, ubx)
    size = lifted.nlp["x"].numel()
    x0, lo, hi = np.zeros(size), np.full(size, -np.inf), np.full(size, np.inf)
    for i, where in enumerate(lifted.positions):
        x0[where] = guess[i]
        lo[lifted.bound_at[i]], hi[lifted.bound_at[i]] = lbx[i], ubx[i]
    return {
        "x0": x0,
        "lbx": lo,
        "ubx": hi,
        "lbg": lifted.lbg,
        "ubg": lifted.ubg,
        "p": start.values.pack(start.problem.shape),
    }


def fatrop_solver(lifted: Lifted, jit: bool) -> ca.Function:
    """fatrop on the lifted NLP, with the manual structure."""
    options = {
        "print_time": False,
        "structure_detection": "manual",
        **lifted.structure,
        "equality": [bool(lo == hi) for lo, hi in zip(lifted.lbg, lifted.ubg, strict=True)],
        "fatrop": {"print_level": 0, "tol": 1e-6, "max_iter": 400},
    }
    if jit:
        options.update(
            {"jit": True, "compiler": "shell", "jit_options": {"flags": ["-O1"], "verbose": False}}
        )
    return ca.nlpsol("lifted", "fatrop", lifted.nlp, options)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="immediate", choices=("immediate", "pump", "bucket"))
    parser.add_argument("--plans", type=int, default=6)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--no-jit", action="store_true")
    args = parser.parse_args(argv)
    starts = captured_starts(args.model, args.plans)
    problem = starts[0].problem
    starts = [s for s in starts if s.problem.shape == problem.shape]
    lifted = lift(problem.ocp)
    built = time.perf_counter()
    fatrop = fatrop_solver(lifted, not args.no_jit)
    print(
        f"fatrop built in {time.perf_counter() - built:.1f} s; stages {lifted.structure['N']},"
        f" nx {max(lifted.structure['nx'])}, {len(starts)} starts of {args.model}"
    )
    shipped = problem.variant(starts[0].variant) if starts[0].variant else problem.solver
    rows: dict[str, list[tuple[float, int, float]]] = {"ipopt": [], "fatrop": []}
    for _ in range(args.repeats):
        for start in starts:
            rows["ipopt"].append(solve_once(shipped, start))
            began = time.perf_counter()
            out = fatrop(**lifted_start(lifted, start))
            ms = (time.perf_counter() - began) * 1e3
            rows["fatrop"].append((ms, int(fatrop.stats()["iter_count"]), float(out["f"])))
    for name, found in rows.items():
        ms = np.array([r[0] for r in found])
        iterations = np.array([r[1] for r in found])
        change = [
            abs(r[2] - b[2]) / max(abs(b[2]), 1e-9)
            for r, b in zip(found, rows["ipopt"], strict=True)
        ]
        print(
            f"{name:>7}: p50 {np.median(ms):6.1f} ms, {iterations.mean():5.1f} iterations, "
            f"{ms.sum() / iterations.sum():.3f} ms each; cost off IPOPT's by "
            f"{np.median(change):.1e} median, {max(change):.1e} at most"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
