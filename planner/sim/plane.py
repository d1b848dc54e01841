"""The sampled vehicle's parts, and the planning model's step that the tracker linearises.

One column per sampled flight; every array has the samples as its last axis
and no function loops over them. The flights themselves are flown by the truth model
(:mod:`planner.sim.truth`); this module holds what it reads (the air, the airframe,
the command) and :func:`in_plane_step`, eq. 13 (or eq. 2) with eq. 6 in the plane: the
planning model, which the tracker of :mod:`planner.sim.tracker` linearises and which
the truth model is with every part switched off.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.model.dynamics import state_derivative

IN_PLANE = slice(0, 5)


@dataclass(frozen=True)
class Air:
    """What the vehicle flies through, per column (m/s): along x_T, across (y_T), vertical."""

    along: np.ndarray
    across: np.ndarray
    vertical: np.ndarray


@dataclass(frozen=True)
class Airframe:
    """The sampled vehicle, per column: drag k (kg/m), K_theta (1/s), thrust scale (-)."""

    drag_k: np.ndarray
    pitch_gain: np.ndarray
    thrust_scale: np.ndarray

    def take(self, columns: np.ndarray) -> Airframe:
        """These columns only."""
        return Airframe(self.drag_k[columns], self.pitch_gain[columns], self.thrust_scale[columns])


@dataclass(frozen=True)
class Command:
    """What the flight stack asks for, per column: theta_ref (rad), total thrust (N), f_y (N)."""

    theta_ref: np.ndarray
    thrust: np.ndarray
    lateral_force: np.ndarray


def rk4(z: np.ndarray, dt: float, rhs) -> np.ndarray:
    """One classical RK4 step of dz/dt = rhs(z) (the F of eq. 16) on whole arrays."""
    k1 = rhs(z)
    k2 = rhs(z + (0.5 * dt) * k1)
    k3 = rhs(z + (0.5 * dt) * k2)
    k4 = rhs(z + dt * k3)
    return z + (dt / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)


def in_plane_step(
    x: np.ndarray, u: np.ndarray, dt, mass, drag_k, pitch_gain, air: Air, vector: float = 0.0
):
    """F of eq. 16 for the plane alone: x (5, n), u = (theta_ref, in-plane thrust) (2, n),
    with the plan's drag (``vector`` 1: eq. 2, else eq. 13).

    The tracker linearises this; ``dt`` and the parameters may be per column.
    """

    def rhs(s):
        return np.array(
            state_derivative(
                list(s),
                u[0],
                u[1],
                mass,
                drag_k,
                pitch_gain,
                air.along,
                air.vertical,
                np,
                air.across,
                vector,
            )
        )

    return rk4(x, dt, rhs)
