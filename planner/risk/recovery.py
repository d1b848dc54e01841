"""The stuck-payload branch after the plan: does the loaded vehicle stop its fall in time?

The paper's 7th test: the release fails, the vehicle keeps its full mass,
and it hit the terrain. As in :func:`planner.report.verify.fly` with
``payload_stuck=True``, the stuck flight follows the plan's controls (or the
tracker) to t_f and then the best a tracker could do, level attitude and
full usable thrust, until it climbs (v_z >= 0) or touches the terrain; after
:data:`planner.sim.grid.RECOVERY_LIMIT_S` still falling but above it counts
as no crash. Columns leave the loop as they resolve, so it costs what the
open ones need.
"""

from __future__ import annotations

import numpy as np

from planner.risk.columns import STUCK, Columns
from planner.sim.grid import RECOVERY_LIMIT_S, RECOVERY_STEP_S, StepGrid
from planner.sim.plane import Airframe, Command, step


def stuck_recovery(
    grid: StepGrid, cols: Columns, z: np.ndarray, min_clearance: np.ndarray
) -> np.ndarray:
    """(C,) True where a stuck column touched the terrain before it climbed."""
    stuck = cols.trigger == STUCK
    crashed = stuck & (min_clearance < 0.0)
    idx = np.nonzero(stuck & ~crashed)[0]
    t = grid.final_time
    z = z[:, idx]
    while idx.size and t < grid.final_time + RECOVERY_LIMIT_S - 1e-9:
        a = cols.airframe
        airframe = Airframe(a.drag_k[idx], a.pitch_gain[idx], a.thrust_scale[idx])
        n = idx.size
        command = Command(
            np.zeros(n), np.full(n, grid.usable_thrust), np.full(n, grid.crosswind_force)
        )
        inverse_mass = 1.0 / (cols.vehicle_mass[idx] + cols.payload_mass[idx])
        air = cols.air(grid, t)
        air = type(air)(air.along[idx], air.across[idx], air.vertical[idx])
        z = step(z, RECOVERY_STEP_S, command, airframe, inverse_mass, air)
        clearance = z[2] - grid.plane.rise * z[0] - grid.side_slope * z[5]
        hit = clearance < 0.0
        crashed[idx[hit]] = True
        keep = ~hit & (z[3] < 0.0)
        idx, z = idx[keep], z[:, keep]
        t += RECOVERY_STEP_S
    return crashed
