"""The abort gate: the last point of the approach from which the drop can be called off.

Up to the release the payload is aboard. Calling the drop off means the best a
tracker can do with the loaded vehicle: level attitude (theta_ref = 0) at the
usable in-plane thrust (eq. 7), flown by the plan's drag law (eq. 2 or eq. 13) with the
whole payload, until the
fall stops and the clearance no longer shrinks; the same pull-out as the
stuck-payload recovery of :mod:`planner.report.verify`, begun at an approach node
instead of after the plan. From the early nodes it only climbs; deeper into the
dive the loaded vehicle sinks through the clearance before it levels out. The gate
is the last approach node (the release node included) up to which every pull-out
keeps the minimum clearance h_min of eq. 18: after it, the drop is committed.

All approach nodes are flown at once, vectorised, in RK4 steps of
:data:`STEP_S` for at most :data:`LIMIT_S`; a pull-out still sinking then,
above h_min, counts as kept (as the stuck-payload recovery counts it).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from planner.model.constants import GRAVITY_MPS2
from planner.model.dynamics import drag, drag_forces, plane_air, rk4_step, state_derivative
from planner.report.manoeuvre import Manoeuvre

STEP_S = 0.05
"""RK4 step of the pull-out (a fifth of the pitch loop's 1 / K_theta at the paper's 4 1/s;
the gate moves by no node against steps of 0.01 s, tests/planner/report/test_abort_gate.py)."""
LIMIT_S = 15.0
"""The pull-out is flown at most this long, as the stuck-payload recovery is."""
TOLERANCE_M = 1e-6
"""A pull-out that touches h_min to within this still keeps it (the plan rides it)."""


@dataclass(frozen=True)
class AbortGate:
    """The last approach node from which the loaded pull-out keeps the clearance.

    Attributes
    ----------
    node : index of the node in the plan's nodes (0: the start).
    time_s : t of that node, seconds from the start of the manoeuvre.
    height_m : the height above the terrain there, m (h of eq. 18).
    px_pz : (p_x, p_z) in the plane T, m.
    pull_out_clearance_m : the least height above the terrain of the pull-out
        begun there, m (at least h_min).
    """

    node: int
    time_s: float
    height_m: float
    px_pz: tuple[float, float]
    pull_out_clearance_m: float


def pull_out_clearances(plan: Manoeuvre, nodes: np.ndarray) -> np.ndarray:
    """(len(nodes),) the least height above the terrain of the loaded pull-out begun at
    each of ``nodes``: level, at the usable in-plane thrust, payload aboard (the plan's
    drag law)."""
    ground = plan.ground
    derivative = _pull_out_derivative(plan, len(nodes))
    x = list(plan.states[nodes].T.copy())
    lowest = x[2] - ground.height_m(x[0])
    flying = np.ones(len(nodes), dtype=bool)
    for _ in range(int(round(LIMIT_S / STEP_S))):
        x = rk4_step(derivative, x, STEP_S)
        height = x[2] - ground.height_m(x[0])
        lowest = np.where(flying, np.minimum(lowest, height), lowest)
        # Recovered: no longer sinking, and the clearance no longer shrinking (a slope).
        flying &= ~((x[3] >= 0.0) & (x[3] - x[1] * ground.slope(x[0]) >= 0.0))
        if not flying.any():
            break
    return lowest


def _pull_out_derivative(plan: Manoeuvre, count: int) -> Callable[[list], list]:
    """dX/dt of ``count`` loaded pull-outs: eq. 2 or eq. 13 (the plan's drag law) with
    eq. 6 at theta_ref = 0 and the in-plane thrust at eq. 7's limit, the
    numbers of :func:`planner.model.dynamics.state_derivative` with
    :meth:`Manoeuvre.in_plane_limit`, eq. 2's drag computed once for both."""
    if plan.profiled:
        return _profiled_derivative(plan, count)
    v, p = plan.scenario.vehicle, plan.plane
    mass = v.mass_kg + plan.scenario.payload.mass_kg
    k, k_theta, vector = v.drag_k_kg_per_m, v.pitch_gain_per_s, plan.drag_vector
    usable = plan.usable_thrust
    limit = np.full(count, plan.thrust_limit)
    zero = np.zeros(count)

    def derivative(x: list) -> list:
        _, vx, _, vz, theta = x
        if vector:
            air = plane_air(vx, vz, p.wind_along, p.wind_across, p.wind_vertical)
            drag_x, drag_y, drag_z = drag_forces(k, air, vector, ops=np)
            across = np.fabs(drag_y)
            thrust = np.sqrt(np.maximum(usable * usable - across * across, 1e-9))
        else:
            drag_x, drag_z = drag(k, vx, p.wind_along, np), drag(k, vz, p.wind_vertical, np)
            thrust = limit
        ax = (thrust * np.sin(theta) - drag_x) / mass
        az = (thrust * np.cos(theta) - drag_z) / mass - GRAVITY_MPS2
        return [vx, ax, vz, az, k_theta * (zero - theta)]

    return derivative


def _profiled_derivative(plan: Manoeuvre, count: int) -> Callable[[list], list]:
    """dX/dt of the pull-outs in a wind profile: the wind at each state's height, and eq. 7's
    limit from that height's crosswind (:func:`state_derivative` as it is)."""
    v = plan.scenario.vehicle
    mass = v.mass_kg + plan.scenario.payload.mass_kg
    zero = np.zeros(count)

    def derivative(x: list) -> list:
        air = plan.air_at(x[0], x[2])
        return state_derivative(
            x,
            zero,
            plan.in_plane_limit(np.column_stack(x)),
            mass,
            v.drag_k_kg_per_m,
            v.pitch_gain_per_s,
            air.wind_along,
            air.wind_vertical,
            ops=np,
            wind_across=air.wind_across,
            vector=plan.drag_vector,
        )

    return derivative


def abort_gate(plan: Manoeuvre) -> AbortGate | None:
    """The abort gate of ``plan``, or None when not even the start can be called off."""
    nodes = np.arange(plan.release_node + 1)
    lowest = pull_out_clearances(plan, nodes)
    h_min = plan.scenario.constraints.min_clearance_m
    kept = lowest >= h_min - TOLERANCE_M
    if not kept[0]:
        return None
    # The gate closes at the first node whose pull-out breaks the clearance.
    k = int(np.argmin(kept)) - 1 if not kept.all() else int(nodes[-1])
    px, _, pz, _, _ = plan.states[k]
    return AbortGate(
        node=k,
        time_s=float(plan.node_times[k]),
        height_m=float(pz - plan.ground.height_m(px)),
        px_pz=(float(px), float(pz)),
        pull_out_clearance_m=float(lowest[k]),
    )


def abort_gate_dict(plan: Manoeuvre) -> dict[str, Any] | None:
    """The plan's ``abort_gate`` (``schemas.AbortGate``): time, height, ENU position and
    the pull-out's least height; None when not even the start can be called off."""
    gate = abort_gate(plan)
    if gate is None:
        return None
    return {
        "time_s": gate.time_s,
        "height_m": gate.height_m,
        "position_m": plan.to_enu(*gate.px_pz),
        "pull_out_min_clearance_m": gate.pull_out_clearance_m,
    }
