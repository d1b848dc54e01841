"""The warm re-plan along a previous plan: the MPC path.

From the vehicle's current state the rest of the plan becomes the initial
guess: the approach still to fly is squeezed into the approach stage, the old
controls are flown again from the current state (so the guess meets the
dynamics of eq. 16 exactly), and the old multipliers start the dual. The
heading is kept.
"""

from __future__ import annotations

import time

import numpy as np

from planner.compiled.solvers import CompiledProblem
from planner.ocp.layout import RawSolution
from planner.ocp.parameters import OcpParameters
from planner.replan.previous import Previous, block
from planner.report.manoeuvre import Manoeuvre
from planner.report.result import SolverFigures
from planner.search.attempts import ACCEPTED, first_success
from planner.search.guess import envelope_guess


def multipliers(
    previous: Previous, problem: CompiledProblem, old: Manoeuvre, t_now: float
) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The stored duals, cut to the fixed-heading problem (the heading rows come last),
    with the approach's moved in time as :func:`shifted_guess` moves its primal.

    Index-aligned duals no longer belong to their variables once the approach is
    squeezed: a thrust the guess holds at full came with the multiplier of an
    earlier interval's lower bound, and IPOPT's first step crashed into the bound.
    """
    lam_w = np.array(previous.lam_w, dtype=float)[: problem.layout.size]
    lam_g = np.array(previous.lam_g, dtype=float)[: problem.n_constraints]
    if lam_w.size != problem.layout.size or lam_g.size != problem.n_constraints:
        return None, None
    grid = _grid(old, t_now)
    n = grid.n
    z_x, z_u = block(lam_w, problem.shape, "X"), block(lam_w, problem.shape, "U")
    # Bound multipliers of the controls: those of the old intervals the new ones span.
    z_u[:n] = z_u[grid.spanned].mean(axis=1)
    # Of the states (pitch limits): the old node at the same time.
    z_x[1 : n + 1] = grid.at_nodes(z_x[: n + 1])[1:]
    # Costates of the approach's dynamics rows (the first 5 n: interval k ends at
    # node k + 1), and the clearance multipliers of its nodes (a measure: they
    # scale with the step).
    dyn = problem.g_slices["dynamics"]
    costates = lam_g[dyn.start : dyn.start + 5 * n].reshape(n, 5)
    nodes = np.vstack([np.zeros(5), costates])
    lam_g[dyn.start : dyn.start + 5 * n] = grid.at_nodes(nodes)[1:].ravel()
    clear = problem.g_slices["clearance"]
    lam_g[clear.start : clear.start + n + 1] = grid.at_nodes(
        lam_g[clear.start : clear.start + n + 1, None]
    )[:, 0] * ((grid.t_rel - t_now) / grid.t_rel)
    # The flight stack's rows of the approach's intervals (one per interval, at its start
    # node): those of the old intervals the new ones span, as the controls' bounds.
    for group in ("thrust_floor", "pitch_rate"):
        rows = problem.g_slices[group]
        if rows.stop - rows.start >= n:
            lam_g[rows.start : rows.start + n] = lam_g[rows.start : rows.start + n][
                grid.spanned
            ].mean(axis=1)
    return lam_w, lam_g


CONTROL_SAMPLES = 8


class _ApproachGrid:
    """The old approach's time from ``t_now`` to the release, on the new n intervals."""

    def __init__(self, old: Manoeuvre, t_now: float) -> None:
        self.n = n = old.shape.approach
        self.t_rel = old.release_time
        self.old_times = old.node_times[: n + 1]
        self.times = t_now + (self.t_rel - t_now) * np.linspace(0.0, 1.0, n + 1)
        # CONTROL_SAMPLES times inside each new interval, and the old interval of each.
        inside = (np.arange(CONTROL_SAMPLES) + 0.5) / CONTROL_SAMPLES
        spans = self.times[1:] - self.times[:-1]
        t_inside = self.times[:-1, None] + spans[:, None] * inside[None, :]
        self.spanned = np.clip(
            np.searchsorted(old.node_times, t_inside, side="right") - 1, 0, n - 1
        )

    def at_nodes(self, old_values: np.ndarray) -> np.ndarray:
        """Old per-node rows (n + 1, m), interpolated in time at the new nodes."""
        return np.column_stack(
            [np.interp(self.times, self.old_times, column) for column in old_values.T]
        )


def shifted_guess(
    problem: CompiledProblem, old: Manoeuvre, current, t_now: float, values: OcpParameters[float]
) -> np.ndarray:
    """The previous solution from ``t_now`` on: the approach squeezed into what is left,
    its controls flown again from the current state (so the guess meets eq. 16)."""
    w = np.concatenate(
        [
            old.states.ravel(),
            old.controls.ravel(),
            _taus(old),
            [old.fall_time],
            *old.release_variables.values(),
            *_branch_parts(old),
        ]
    )
    grid = _grid(old, t_now)
    n, t_rel = grid.n, grid.t_rel
    controls = block(w, problem.shape, "U")
    # Each new interval flies the mean of the old controls over the time it spans
    # (8 samples inside it): the re-flown approach then keeps to the old one within
    # centimetres, where flying each interval's control at its new start time drifted
    # 0.4-2 m by the release, and IPOPT took 8 iterations instead of 5.
    controls[:n] = old.controls[grid.spanned].mean(axis=1)
    block(w, problem.shape, "tau")[0] = t_rel - t_now
    assert problem.approach_rollout is not None, "a re-plan's heading is fixed"
    p = values.pack(problem.shape)
    (flown,) = problem.approach_rollout(np.asarray(current), controls[:n].T, t_rel - t_now, p)
    block(w, problem.shape, "X")[: n + 1] = flown.T
    return w


def _branch_parts(plan: Manoeuvre) -> list[np.ndarray]:
    """XF, UF and tau_F of a plan's stuck-payload branch, flat (none without one)."""
    branch = plan.failsafe
    if branch is None:
        return []
    k = plan.release_node
    tau_f = branch.final_time - plan.release_time
    return [branch.states[k + 1 :].ravel(), branch.controls[k:].ravel(), np.array([tau_f])]


_LAST_GRID: list[tuple[Manoeuvre, float, _ApproachGrid]] = []


def _grid(old: Manoeuvre, t_now: float) -> _ApproachGrid:
    """The approach grid of ``old`` at ``t_now``, built once for the guess and the
    multipliers of one re-plan (a manoeuvre is frozen: the same object, the same grid)."""
    if _LAST_GRID and _LAST_GRID[0][0] is old and _LAST_GRID[0][1] == t_now:
        return _LAST_GRID[0][2]
    grid = _ApproachGrid(old, t_now)
    _LAST_GRID[:] = [(old, t_now, grid)]
    return grid


def _taus(plan: Manoeuvre) -> list[float]:
    return [t1 - t0 for _, t0, t1, _ in plan.stage_bounds()]


def resolve(
    problem: CompiledProblem,
    previous: Previous,
    values: OcpParameters[float],
    t_now: float,
    figures: SolverFigures,
    warm: bool,
    deadline: float,
    fixed_tau: dict[str, float] | None,
) -> RawSolution:
    """The previous plan's problem from the current state (``values``' start): warm from
    the shifted solution and its multipliers, then cold from it, then from the envelope
    guess, each fallback only while ``deadline`` (``time.perf_counter()``) has not passed."""
    old = previous.manoeuvre
    current = (values.px0, values.vx0, values.pz0, values.vz0, values.theta0)
    guess = shifted_guess(problem, old, current, t_now, values)
    lam_w, lam_g = multipliers(previous, problem, old, t_now)
    raw = problem.solve(
        values,
        guess,
        fixed_tau=fixed_tau,
        lam_w=lam_w if warm else None,
        lam_g=lam_g if warm else None,
        variant="warm" if warm else None,
    )
    figures.count(raw)
    fallbacks = ([guess] if warm else []) + [None]  # None: the envelope guess.
    for fallback in fallbacks:
        if raw.return_status in ACCEPTED or time.perf_counter() >= deadline:
            break
        if fallback is None:
            fallback = envelope_guess(problem, values, old.heading_xy)
        raw = first_success(problem, values, [fallback], figures, fixed_tau)
    return raw
