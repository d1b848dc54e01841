"""Re-planning along a stored plan: the MPC path.

From the vehicle's current state the rest of the plan becomes the initial
guess: the approach still to fly is squeezed into the approach stage, the old
controls are flown again from the current state (so the guess meets the
dynamics of eq. 16 exactly), and the old multipliers start the dual. The
heading is kept.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Mapping
from dataclasses import replace
from functools import lru_cache
from typing import Any

import numpy as np

from planner.compiled.solvers import CompiledProblem
from planner.model.errors import ScenarioError
from planner.model.release import release_intervals
from planner.model.scenario import Scenario
from planner.ocp.layout import Layout, ProblemShape, layout_of, pack_parameters
from planner.report.manoeuvre import Manoeuvre


def previous_manoeuvre(previous: Mapping[str, Any]) -> Manoeuvre:
    """The manoeuvre of a stored plan dict, rebuilt from its solution."""
    solution = previous.get("solution")
    if previous.get("status") != "optimal" or not solution:
        raise ScenarioError(
            "plan",
            f"only an optimal plan with its solution can be re-planned; this one is "
            f"{previous.get('status')!r}: plan it afresh",
        )
    scenario = Scenario.from_dict(previous["request"])
    free = ProblemShape(
        solution["release_model"],
        solution["approach"],
        solution["release"],
        solution["recovery"],
        bool(solution["heading_free"]),
        bool(solution.get("failsafe", False)),
        keep_out=bool(solution.get("keep_out", False)),
    )
    shape = replace(free, heading_free=False)
    release = scenario.payload.release
    nodes = scenario.nodes
    expected = ProblemShape(
        release.model,
        nodes.approach,
        release_intervals(release, nodes.release),
        nodes.recovery,
        False,
        scenario.safety.stuck_payload,
        keep_out=scenario.fire_zone.keep_out,
    )
    if shape != expected:
        raise ScenarioError("plan.solution", "the stored solution does not match its request")
    layout = _layout(shape)
    w = np.asarray(solution["w"], dtype=float)[: layout.size]
    psi = np.radians(float(previous["heading_deg"]))
    return Manoeuvre.from_parts(
        scenario, shape, _unpack(w, shape), (float(np.sin(psi)), float(np.cos(psi)))
    )


def multipliers(
    solution: Mapping[str, Any], problem: CompiledProblem, old: Manoeuvre, t_now: float
) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The stored duals, cut to the fixed-heading problem (the heading rows come last),
    with the approach's moved in time as :func:`shifted_guess` moves its primal.

    Index-aligned duals no longer belong to their variables once the approach is
    squeezed: a thrust the guess holds at full came with the multiplier of an
    earlier interval's lower bound, and IPOPT's first step crashed into the bound.
    """
    lam_w = np.array(solution["lam_w"], dtype=float)[: problem.layout.size]
    lam_g = np.array(solution["lam_g"], dtype=float)[: problem.n_constraints]
    if lam_w.size != problem.layout.size or lam_g.size != problem.n_constraints:
        return None, None
    grid = _grid(old, t_now)
    n = grid.n
    z_x, z_u = _block(lam_w, problem.shape, "X"), _block(lam_w, problem.shape, "U")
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
    return lam_w, lam_g


def state_in_plane(state: Mapping[str, Any], heading_xy) -> tuple[float, ...]:
    """(p_x, v_x, p_z, v_z, theta) of an ENU vehicle state in the plane of ``heading_xy``."""
    e, n = heading_xy
    x, y, z = (float(v) for v in state["position_m"])
    ve, vn, vz = (float(v) for v in state["velocity_mps"])
    return (x * e + y * n, ve * e + vn * n, z, vz, float(state["pitch_rad"]))


def time_along(
    plan: Manoeuvre, current: tuple[float, ...], samples: list[Mapping[str, Any]]
) -> float:
    """Time of the planned approach sample nearest to the current position."""
    e, n = plan.heading_xy
    t_rel = plan.release_time
    # The samples are in time order: those of the approach come first.
    count = bisect.bisect_left(samples, t_rel, key=lambda s: s["t_s"])
    if current[0] >= plan.states[plan.release_node, 0] or count == 0:
        raise ScenarioError(
            "state.position_m",
            f"the vehicle is at or past the release point ({plan.states[plan.release_node, 0]:.1f}"
            f" m along the run); the recovery is the tracker's to fly, not a re-plan's",
        )
    position = np.array([s["position_m"] for s in samples[:count]], dtype=float)
    along = position[:, 0] * e + position[:, 1] * n
    i = int(np.argmin(np.hypot(along - current[0], position[:, 2] - current[2])))
    return float(samples[i]["t_s"])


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
    problem: CompiledProblem, old: Manoeuvre, current, t_now: float, values: dict[str, float]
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
    controls = _block(w, problem.shape, "U")
    # Each new interval flies the mean of the old controls over the time it spans
    # (8 samples inside it): the re-flown approach then keeps to the old one within
    # centimetres, where flying each interval's control at its new start time drifted
    # 0.4-2 m by the release, and IPOPT took 8 iterations instead of 5.
    controls[:n] = old.controls[grid.spanned].mean(axis=1)
    _block(w, problem.shape, "tau")[0] = t_rel - t_now
    assert problem.approach_rollout is not None, "a re-plan's heading is fixed"
    p = pack_parameters(values, problem.shape)
    (flown,) = problem.approach_rollout(np.asarray(current), controls[:n].T, t_rel - t_now, p)
    _block(w, problem.shape, "X")[: n + 1] = flown.T
    return w


def _branch_parts(plan: Manoeuvre) -> list[np.ndarray]:
    """XF, UF and tau_F of a plan's stuck-payload branch, flat (none without one)."""
    branch = plan.failsafe
    if branch is None:
        return []
    k = plan.release_node
    tau_f = branch.final_time - plan.release_time
    return [branch.states[k + 1 :].ravel(), branch.controls[k:].ravel(), np.array([tau_f])]


@lru_cache(maxsize=64)
def _layout(shape: ProblemShape) -> Layout:
    """The layout of ``shape``, built once (do not modify it)."""
    return layout_of(shape)


@lru_cache(maxsize=64)
def _slices(shape: ProblemShape) -> dict[str, tuple[slice, tuple[int, ...]]]:
    """Each block's slice of the flat vector and its shape: ``Layout.slice`` recomputes
    the size on every call, a tenth of a re-plan's Python before this."""
    return {
        name: (slice(start, start + math.prod(dims)), dims)
        for name, (start, dims) in _layout(shape).blocks.items()
    }


def _block(w: np.ndarray, shape: ProblemShape, name: str) -> np.ndarray:
    """The block ``name`` of the flat vector ``w`` as a view (writes go into ``w``)."""
    where, dims = _slices(shape)[name]
    return w[where].reshape(dims)


def _unpack(w: np.ndarray, shape: ProblemShape) -> dict[str, np.ndarray]:
    """``w`` by block, as :meth:`Layout.unpack` does (views into ``w``)."""
    return {name: w[where].reshape(dims) for name, (where, dims) in _slices(shape).items()}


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
