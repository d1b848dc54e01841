"""The columns of a Monte Carlo flight: one sampled flight each, with its release trigger.

A column is a sample of :class:`planner.risk.draws.Draws` with a release
trigger (:data:`TIME`, :data:`IMPACT` or :data:`STUCK`). :class:`Columns`
expands the draws each column reads once (the airframe, the masses, the
release delay, the per-flight wind error and navigation bias) and gathers
the large ones (gusts, navigation noise) per step.
"""

from __future__ import annotations

import numpy as np

from planner.risk.draws import Draws
from planner.sim.grid import StepGrid
from planner.sim.plane import Air, Airframe

TIME, IMPACT, STUCK = 0, 1, 2
"""Release triggers of a column: the clock, the predicted impact, never (stuck payload)."""
MEASURED_ROWS = [0, 1, 2, 3, 5, 6]
"""p_x, v_x, p_z, v_z, p_y, v_y: the rows of the state z a navigation estimate has."""


class Columns:
    """The draws of each column: small arrays expanded once, large ones gathered per step."""

    def __init__(self, draws: Draws, sample: np.ndarray, trigger: np.ndarray) -> None:
        d = draws
        self.draws, self.sample, self.trigger = d, sample, trigger
        self.count = len(sample)
        self.airframe = Airframe(d.drag_k[sample], d.pitch_gain[sample], d.thrust_scale[sample])
        self.vehicle_mass = d.vehicle_mass[sample]
        self.payload_mass = d.payload_mass[sample]
        self.release_delay = d.release_delay[sample]
        self.wind_error = d.wind_error[:, sample]
        self.bias = d.position_bias[:, sample]
        self.identity = np.array_equal(sample, np.arange(d.samples))

    def air(self, grid: StepGrid, t: float) -> Air:
        """The planned wind, its error and the gusts at time ``t`` (per column)."""
        knots = self.draws.knot_times
        j = int(np.clip(np.searchsorted(knots, t, side="right") - 1, 0, len(knots) - 2))
        share = min(max((t - knots[j]) / (knots[j + 1] - knots[j]), 0.0), 1.0)
        gusts = self.draws.gusts
        g = gusts[:, j] + share * (gusts[:, j + 1] - gusts[:, j])
        return self._with_wind(grid, g if self.identity else g[:, self.sample])

    def air_at_steps(self, grid: StepGrid) -> np.ndarray:
        """The gusts at every step's start (M, 3, samples), interpolated once."""
        knots = self.draws.knot_times
        t = grid.times[:-1]
        j = np.clip(np.searchsorted(knots, t, side="right") - 1, 0, len(knots) - 2)
        share = np.clip((t - knots[j]) / (knots[j + 1] - knots[j]), 0.0, 1.0)[:, None, None]
        # Knots first: a step's gusts are then one contiguous block, not a strided gather.
        gusts = np.ascontiguousarray(np.moveaxis(self.draws.gusts, 1, 0))
        before = gusts[j]
        return before + share * (gusts[j + 1] - before)

    def air_of(self, grid: StepGrid, gusts: np.ndarray) -> Air:
        """The air of one step's gusts (3, samples), a row of :meth:`air_at_steps`."""
        return self._with_wind(grid, gusts if self.identity else gusts[:, self.sample])

    def _with_wind(self, grid: StepGrid, g: np.ndarray) -> Air:
        e, p = self.wind_error, grid.plane
        return Air(
            p.wind_along + e[0] + g[0], p.wind_across + e[1] + g[1], p.wind_vertical + e[2] + g[2]
        )

    def measured(self, z: np.ndarray, k: int) -> np.ndarray:
        """The estimate (6, C): p_x, v_x, p_z, v_z, p_y, v_y with noise and the flight's bias."""
        noise = self.draws.navigation_noise[:, k]
        measured = z[MEASURED_ROWS] + (noise if self.identity else noise[:, self.sample])
        measured[0] += self.bias[0]
        measured[4] += self.bias[1]
        measured[2] += self.bias[2]
        return measured
