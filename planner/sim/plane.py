"""The sampled vehicle: eq. 13 in plane T with the pitch loop (eq. 6), and a lateral channel.

One column per sampled flight; every array has the samples as its last axis
and no function loops over them. The in-plane rows are
:func:`planner.model.dynamics.state_derivative` itself (with ``ops=numpy``),
so a sampled flight without uncertainty is the plan's own model.

The plan is planar: the roll holds the planned crosswind (eq. 7) and the
vehicle stays on the track. A real flight is pushed across by the wind the
plan did not know, so this model adds the across-track state (p_y, v_y) and
the lateral thrust f_y, which a roll loop of the same first order as eq. 6
(gain K_theta) brings to its reference. The thrust vector of magnitude F then
leaves ``sqrt(F^2 - f_y^2)`` in the plane: eq. 7 with the roll's actual force
in place of the planned crosswind drag.

State z = (p_x, v_x, p_z, v_z, theta, p_y, v_y, f_y), shape (8, columns).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.model.dynamics import drag, state_derivative

STATE_ROWS = 8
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


@dataclass(frozen=True)
class Command:
    """What the flight stack asks for, per column: theta_ref (rad), total thrust (N), f_y (N)."""

    theta_ref: np.ndarray
    thrust: np.ndarray
    lateral_force: np.ndarray


@dataclass(frozen=True)
class _Held:
    """What is constant over one step: the actual thrust, the roll's target, the mass."""

    theta_ref: np.ndarray
    thrust: np.ndarray
    lateral_target: np.ndarray
    mass: np.ndarray
    inverse_mass: np.ndarray


def derivative(z: np.ndarray, held: _Held, airframe: Airframe, air: Air) -> np.ndarray:
    """dz/dt: eq. 13 with eq. 6 in the plane, and the lateral channel (8, columns)."""
    f_y = z[7]
    in_plane = np.sqrt(np.maximum(held.thrust * held.thrust - f_y * f_y, 0.0))
    rows = state_derivative(
        list(z[IN_PLANE]),
        held.theta_ref,
        in_plane,
        held.mass,
        airframe.drag_k,
        airframe.pitch_gain,
        air.along,
        air.vertical,
        ops=np,
    )
    v_y = z[6]
    a_y = (f_y - drag(airframe.drag_k, v_y, air.across, ops=np)) * held.inverse_mass
    roll = airframe.pitch_gain * (held.lateral_target - f_y)
    return np.array([*rows, v_y, a_y, roll])


def rk4(z: np.ndarray, dt: float, rhs) -> np.ndarray:
    """One classical RK4 step of dz/dt = rhs(z) (the F of eq. 16) on whole arrays."""
    k1 = rhs(z)
    k2 = rhs(z + (0.5 * dt) * k1)
    k3 = rhs(z + (0.5 * dt) * k2)
    k4 = rhs(z + dt * k3)
    return z + (dt / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)


def step(
    z: np.ndarray, dt: float, command: Command, airframe: Airframe, inverse_mass, air: Air
) -> np.ndarray:
    """The sampled flights one step on, the command and the air held over it.

    The motors give ``thrust_scale`` times the commanded thrust, in whichever
    direction the attitude points it (so the roll's force scales alike).
    """
    scale = airframe.thrust_scale
    held = _Held(
        command.theta_ref,
        scale * command.thrust,
        scale * command.lateral_force,
        1.0 / inverse_mass,
        inverse_mass,
    )
    return rk4(z, dt, lambda s: derivative(s, held, airframe, air))


def in_plane_step(x: np.ndarray, u: np.ndarray, dt, mass, drag_k, pitch_gain, air: Air):
    """F of eq. 16 for the plane alone: x (5, n), u = (theta_ref, in-plane thrust) (2, n).

    The tracker linearises this; ``dt`` and the parameters may be per column.
    """

    def rhs(s):
        return np.array(
            state_derivative(
                list(s), u[0], u[1], mass, drag_k, pitch_gain, air.along, air.vertical, ops=np
            )
        )

    return rk4(x, dt, rhs)
