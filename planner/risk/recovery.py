"""After the plan: every sampled flight levels off until it is safe, or touches the terrain.

A plan ends at t_f in its terminal box, but a sampled flight may still be sinking
there, and a stuck payload's always is (the paper's 7th test: the release fails, the
vehicle keeps its full mass, and it hit the terrain). So every column, released or
stuck, flies on after t_f as a tracker's best effort would: level attitude and the
vehicle's whole usable thrust (:func:`planner.report.verify.levelling_thrust_n`, the
re-flight's rule), until it is **safe**:

- climbing, v_z >= 0, and its clearance not shrinking (eq. 18's h' >= 0 on a slope);
- at a pitch at which that thrust holds its weight, f cos(theta) >= m g (so it does
  not sink again as it levels: the failsafe branch's terminal box);

or until it touches the terrain. After :data:`planner.sim.grid.RECOVERY_LIMIT_S` still
falling but above it counts as no contact. Columns leave the loop as they resolve, so it
costs what the open ones need; the clearance of a column that has left is held at its
last value (a lower bound: it is climbing).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.airspace.clearance import exact_clearance_m
from planner.model.constants import GRAVITY_MPS2
from planner.risk.columns import Columns
from planner.sim.grid import RECOVERY_LIMIT_S, RECOVERY_STEP_S, StepGrid
from planner.sim.plane import Air, Command
from planner.sim.truth import step


@dataclass(frozen=True)
class Tail:
    """The flights after t_f: the least clearance over the whole flight (C,), whether each
    touched the terrain (C,), and the clearance at each tail step (T,), (T, C)."""

    min_clearance: np.ndarray
    touched: np.ndarray
    times: np.ndarray
    clearance: np.ndarray


def safe(z: np.ndarray, grid: StepGrid, thrust: float, mass: np.ndarray) -> np.ndarray:
    """(C,) climbing, the clearance not shrinking, and level enough to hold the weight."""
    rise = grid.plane.rise if grid.ground is None else grid.ground.slope(z[0])
    rate = z[3] - rise * z[1] - grid.side_slope * z[6]
    return (z[3] >= 0.0) & (rate >= 0.0) & (thrust * np.cos(z[4]) >= mass * GRAVITY_MPS2)


def level_off(
    grid: StepGrid, cols: Columns, z: np.ndarray, aboard: np.ndarray, min_clearance: np.ndarray
) -> Tail:
    """Fly every column (state ``z`` at t_f, ``aboard`` kg of payload) after the plan until
    it is safe or touches the terrain (module docstring)."""
    thrust = grid.levelling_thrust
    mass = cols.vehicle_mass + aboard
    least, touched = min_clearance.copy(), min_clearance < 0.0
    clearance = grid_clearance(grid, z)
    idx = np.nonzero(~touched & ~safe(z, grid, thrust, mass))[0]
    z = z[:, idx]
    t, times, tail = grid.final_time, [], []
    steps = math.floor(RECOVERY_LIMIT_S / RECOVERY_STEP_S + 1e-9)
    for _ in range(steps):
        if not idx.size:
            break
        n = idx.size
        command = Command(
            np.zeros(n), np.full(n, thrust), np.full(n, float(grid.lateral_force[-1]))
        )
        if grid.wind is None:
            air = cols.air(grid, t)
            air = Air(air.along[idx], air.across[idx], air.vertical[idx])
        else:  # the profile at the columns' own heights
            air = cols.air(grid, t, z, idx)
        z = step(
            z, RECOVERY_STEP_S, command, cols.airframe.take(idx), 1.0 / mass[idx], air, grid.flown
        )
        t += RECOVERY_STEP_S
        now = grid_clearance(grid, z)
        clearance = clearance.copy()
        clearance[idx] = now
        least[idx] = np.minimum(least[idx], now)
        hit = now < 0.0
        touched[idx[hit]] = True
        times.append(t)
        tail.append(clearance)
        keep = ~hit & ~safe(z, grid, thrust, mass[idx])
        idx, z = idx[keep], z[:, keep]
    shape = (len(tail), len(least))
    return Tail(least, touched, np.array(times), np.array(tail).reshape(shape))


def grid_clearance(grid: StepGrid, z: np.ndarray) -> np.ndarray:
    """Eq. 18 with the terrain extended across the track: h = p_z - rise p_x - side p_y;
    over a DEM h = p_z - h(p_x), its raster along the heading; with obstacles the least
    of that and the exact distance to each (a flight in a tree line touches it)."""
    if grid.ground is not None:
        clearance = z[2] - grid.ground.height_m(z[0])
    else:
        clearance = z[2] - grid.plane.rise * z[0] - grid.side_slope * z[5]
    if not grid.obstacles:
        return clearance
    east, north = grid.heading_xy
    # (p_x, p_y) along x_T and y_T = (-north, east), the left normal (eq. 7's frame).
    points = np.column_stack((z[0] * east - z[5] * north, z[0] * north + z[5] * east, z[2]))
    for obstacle in grid.obstacles:
        clearance = np.minimum(clearance, exact_clearance_m(obstacle, points))
    return clearance
