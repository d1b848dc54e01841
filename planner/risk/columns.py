"""The columns of a Monte Carlo flight: one sampled flight each, with its release trigger.

A column is a sample of :class:`planner.risk.draws.Draws` with a release
trigger (:data:`TIME`, :data:`IMPACT` or :data:`STUCK`). :class:`Columns`
expands the draws each column reads once (the airframe, the masses, the
release delay, the per-flight wind error and navigation bias) and gathers
the large ones (gusts, navigation noise) per step.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from planner.risk.draws import Draws
from planner.sim.grid import StepGrid
from planner.sim.plane import Air, Airframe
from planner.sim.profile_air import perturbed_profile_air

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
        self.wind_scale = d.wind_scale[sample] if d.wind_scale.size else d.wind_scale
        self.wind_rotation = d.wind_rotation[sample] if d.wind_rotation.size else d.wind_rotation
        self.bias = d.position_bias[:, sample]
        self.identity = np.array_equal(sample, np.arange(d.samples))

    def air(
        self, grid: StepGrid, t: float, z: np.ndarray | None = None, columns: Any = None
    ) -> Air:
        """The planned wind, its error and the gusts at time ``t`` (per column); with a
        wind profile at the heights of ``z`` (9, C), the state of ``columns`` (default:
        all)."""
        knots = self.draws.knot_times
        j = int(np.clip(np.searchsorted(knots, t, side="right") - 1, 0, len(knots) - 2))
        share = min(max((t - knots[j]) / (knots[j + 1] - knots[j]), 0.0), 1.0)
        gusts = self.draws.gusts
        g = gusts[:, j] + share * (gusts[:, j + 1] - gusts[:, j])
        return self._with_wind(grid, g if self.identity else g[:, self.sample], z, columns)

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

    def air_of(self, grid: StepGrid, gusts: np.ndarray, z: np.ndarray | None = None) -> Air:
        """The air of one step's gusts (3, samples), a row of :meth:`air_at_steps`; with a
        wind profile at the heights of the columns' state ``z``."""
        return self._with_wind(grid, gusts if self.identity else gusts[:, self.sample], z)

    def _with_wind(
        self, grid: StepGrid, g: np.ndarray, z: np.ndarray | None = None, columns: Any = None
    ) -> Air:
        if grid.wind is not None and z is not None:
            mean = self.true_wind(grid, z[0], z[5], z[2], columns)
            if columns is not None:
                g = g[:, columns]
            return Air(mean[0] + g[0], mean[1] + g[1], mean[2] + g[2])
        e, p = self.wind_error, grid.plane
        return Air(
            p.wind_along + e[0] + g[0], p.wind_across + e[1] + g[1], p.wind_vertical + e[2] + g[2]
        )

    def true_wind(self, grid: StepGrid, px: Any, py: Any, pz: Any, columns: Any = None) -> tuple:
        """Each column's true mean wind (along, across, vertical) at (p_x, p_y, p_z): the
        profile perturbed (:func:`perturbed_profile_air`), or the planned uniform wind and
        its error."""
        if grid.wind is None:
            e, p = self.wind_error, grid.plane
            return (p.wind_along + e[0], p.wind_across + e[1], p.wind_vertical + e[2])
        scale, rotation = self.wind_scale, self.wind_rotation
        if columns is not None:
            scale, rotation = scale[columns], rotation[columns]
        return perturbed_profile_air(grid.wind, px, py, pz, scale, rotation)

    def measured(self, z: np.ndarray, k: int) -> np.ndarray:
        """The estimate (6, C): p_x, v_x, p_z, v_z, p_y, v_y with noise and the flight's bias."""
        noise = self.draws.navigation_noise[:, k]
        measured = z[MEASURED_ROWS] + (noise if self.identity else noise[:, self.sample])
        measured[0] += self.bias[0]
        measured[4] += self.bias[1]
        measured[2] += self.bias[2]
        return measured
