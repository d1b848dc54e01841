"""Probe: fatrop against IPOPT on the stage-wise lifted form of the paper's drop.

Not part of ``make bench``: a measurement to build on (bench/README.md, "what
would go further"). The planner's NLP (planner/ocp.py) keeps the stage
durations and the fall time as global variables, which breaks the stage
structure fatrop needs. Here they are lifted into constant states, so that
every stage k holds x_k = (p_x, v_x, p_z, v_z, theta, tau_a, tau_c, t_ff) and
u_k = (theta_ref, u), ordered x0, u0, x1, u1, ... with the dynamics rows of
each stage first (structure detection "auto"). Immediate release, no wind,
level ground, 40 approach and 40 recovery intervals, cost t_f + p_z - v_x at
release.

Then the re-plan's case: each solver starts again from its own solution (primal and
multipliers) with the vehicle's start moved 0.5 m on, IPOPT with the planner's warm
options (:data:`~planner.compiled.solver_options.WARM_IPOPT`), fatrop with a small
barrier and bound push (CasADi's fatrop takes no ``warm_start_init_point``).

    .venv/bin/python -m bench.replan.probe_fatrop
"""

from __future__ import annotations

import math
import statistics
import time

import casadi as ca

from planner.compiled.solver_options import WARM_IPOPT
from planner.model.constants import GRAVITY_MPS2
from planner.model.dynamics import rk4_step, state_derivative

N_APPROACH, N_RECOVERY = 40, 40
M_UAV, M_PAYLOAD, THRUST, K_DRAG, K_THETA, H_MIN = 3.02, 0.85, 40.8, 0.17, 4.0, 3.0


def lifted_problem():
    """The NLP dict, its bounds and guess, and which rows are equalities."""
    n = N_APPROACH + N_RECOVERY
    w, lbw, ubw, w0 = [], [], [], []
    rows, lbg, ubg = [], [], []

    def constrain(expr, lo, hi):
        for r in range(expr.numel()):
            rows.append(expr[r])
            lbg.append(lo)
            ubg.append(hi)

    x = ca.SX.sym("X0", 8)
    w.append(x)
    start = [-40.0, 0.0, 25.0, 0.0, 0.0]
    lbw += [*start, N_APPROACH * 1e-3, N_RECOVERY * 1e-3, 0.0]
    ubw += [*start, N_APPROACH * 1.0, N_RECOVERY * 1.0, 30.0]
    w0 += [*start, 3.5, 2.0, 0.8]
    cost = 0
    for k in range(n):
        u = ca.SX.sym(f"U{k}", 2)
        w.append(u)
        lbw += [-math.pi / 2, 0.0]
        ubw += [math.pi / 2, 1.0]
        w0 += [0.5, 1.0]
        approach = k < N_APPROACH
        mass = M_UAV + M_PAYLOAD if approach else M_UAV
        dt = x[5] / N_APPROACH if approach else x[6] / N_RECOVERY
        nxt = rk4_step(
            lambda z, u=u, mass=mass: state_derivative(
                z, u[0], u[1] * THRUST, mass, K_DRAG, K_THETA, 0.0, 0.0
            ),
            [x[j] for j in range(5)],
            dt,
        )
        x_next = ca.SX.sym(f"X{k + 1}", 8)
        w.append(x_next)
        s = (k + 1) / n
        lbw += [-ca.inf] * 4 + [-math.pi / 2] + [-ca.inf] * 3
        ubw += [ca.inf] * 4 + [math.pi / 2] + [ca.inf] * 3
        w0 += [-40.0 + 45.0 * s, 8.0, 25.0 - 15.0 * s, -2.0, 0.5, 3.5, 2.0, 0.8]
        constrain(x_next - ca.vertcat(*nxt, x[5], x[6], x[7]), 0.0, 0.0)  # dynamics
        constrain(x[2] - H_MIN, 0.0, ca.inf)  # clearance (level ground)
        if k == N_APPROACH:  # release: the payload falls onto the target
            constrain(x[0] + x[1] * x[7], 0.0, 0.0)
            constrain(x[2] + x[3] * x[7] - 0.5 * GRAVITY_MPS2 * x[7] ** 2, 0.0, 0.0)
            cost += x[2] - x[1]
        x = x_next
    constrain(x[2] - H_MIN, 0.0, ca.inf)
    for i in (0, 1, 3):  # past the target, moving forward, climbing
        constrain(x[i], 0.0, ca.inf)
    cost += x[5] + x[6]
    nlp = {"x": ca.vertcat(*w), "f": cost, "g": ca.vertcat(*rows)}
    args = {"x0": w0, "lbx": lbw, "ubx": ubw, "lbg": lbg, "ubg": ubg}
    equality = [lo == hi for lo, hi in zip(lbg, ubg, strict=True)]
    return nlp, args, equality


SOLVERS = {
    "ipopt": ("ipopt", {"ipopt": {"print_level": 0, "sb": "yes", "mu_strategy": "adaptive"}}),
    "fatrop": ("fatrop", {"structure_detection": "auto", "fatrop": {"print_level": 0}}),
}
WARM = {
    "ipopt": {"ipopt": {"print_level": 0, "sb": "yes", **WARM_IPOPT}},
    "fatrop": {"fatrop": {"print_level": 0, "mu_init": 1e-6, "bound_push": 1e-6}},
}


def timed(solver: ca.Function, args: dict, repeats: int = 7) -> tuple[dict, float]:
    """The solver's answer and its median wall time in ms (after one untimed call)."""
    out = solver(**args)
    walls = []
    for _ in range(repeats):
        started = time.perf_counter()
        out = solver(**args)
        walls.append((time.perf_counter() - started) * 1e3)
    return out, statistics.median(walls)


def main() -> int:
    nlp, args, equality = lifted_problem()
    moved = {**args, "lbx": list(args["lbx"]), "ubx": list(args["ubx"])}
    moved["lbx"][0] = moved["ubx"][0] = args["lbx"][0] + 0.5  # the vehicle flew on
    for name, (plugin, options) in SOLVERS.items():
        extra = {"equality": equality} if plugin == "fatrop" else {}
        solver = ca.nlpsol(name, plugin, nlp, {"print_time": False, **options, **extra})
        out, wall_ms = timed(solver, args)
        stats = solver.stats()
        evaluations = sum(v for k, v in stats.items() if k.startswith("t_wall_nlp")) * 1e3
        iterations = stats.get("iter_count", 0)
        print(
            f"{name:6s} J {float(out['f']):.6f}  iterations {iterations}  solve {wall_ms:.1f} ms"
            f"  function evaluations {evaluations:.1f} ms"
            f"  solver's own work {(wall_ms - evaluations) / max(iterations, 1):.2f} ms/iteration"
        )
        warm = ca.nlpsol(
            f"{name}_warm", plugin, nlp, {"print_time": False, **options, **WARM[name], **extra}
        )
        start = {**moved, "x0": out["x"], "lam_x0": out["lam_x"], "lam_g0": out["lam_g"]}
        again, warm_ms = timed(warm, start)
        print(
            f"{name:6s} warm, the start 0.5 m on: J {float(again['f']):.6f}  iterations "
            f"{warm.stats().get('iter_count', 0)}  solve {warm_ms:.1f} ms"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
