"""The vehicle in the plane T: eqs. 2, 6 and 13, and one RK4 step (the F of eq. 16).

State X = (p_x, v_x, p_z, v_z, theta); control (theta_ref, f) with f the
thrust left in the plane after the roll holds the crosswind (f_th c_th of
eq. 7). Drag is quadratic in the airspeed v - w, in one of two forms:

- per axis, eq. 13: ``k (v_i - w_i) |v_i - w_i|`` on each axis, the planning model of
  the paper;
- vector, eq. 2: ``k |v - w| (v - w)``, the paper's physics, with |v - w| the whole
  airspeed (along, across and vertical: the vehicle holds its track, so the crosswind is
  an airspeed across).

``vector`` selects the form: 0 is eq. 13, 1 is eq. 2 (a number, or the OCP's parameter
``drag_vector``, so one compiled problem serves both).

The functions take plain floats or CasADi symbols alike (CasADi's maths
functions accept both), or numpy arrays with ``ops=numpy``: one definition
serves the compiled problem, the re-flight of :mod:`planner.report.verify` and the
vectorised sampling of :mod:`planner.report.trajectory`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import casadi as ca

from planner.model.constants import GRAVITY_MPS2

STATE_NAMES = ("p_x", "v_x", "p_z", "v_z", "theta")
AIRSPEED_FLOOR_M2_S2 = 1e-4
"""m^2/s^2: added under the root of eq. 2's |v - w| so that its slope stays finite in still
air (0.01 m/s: a drag error below 2 mN at any speed)."""


def drag(k, velocity, wind, ops=ca):
    """f_D along one axis, per axis: k (v - w) |v - w| (eq. 13)."""
    airspeed = velocity - wind
    return k * airspeed * ops.fabs(airspeed)


def is_per_axis(vector: Any) -> bool:
    """Whether ``vector`` is the plain number 0 (eq. 13): the cheap path, no root."""
    return isinstance(vector, int | float) and vector == 0


def airspeed_norm(air: Sequence, ops=ca):
    """|v - w| of eq. 2 from its components (with :data:`AIRSPEED_FLOOR_M2_S2`)."""
    return ops.sqrt(sum(a * a for a in air) + AIRSPEED_FLOOR_M2_S2)


def drag_forces(k, air: Sequence, vector=0.0, ops=ca) -> list:
    """f_D on each axis of the airspeed ``air`` = v - w: k a_i |a_i| (eq. 13, ``vector`` 0)
    or k |v - w| a_i (eq. 2, ``vector`` 1)."""
    if is_per_axis(vector):
        return [k * a * ops.fabs(a) for a in air]
    speed = airspeed_norm(air, ops)
    return [k * a * ((1 - vector) * ops.fabs(a) + vector * speed) for a in air]


def plane_air(vx, vz, wind_along, wind_across, wind_vertical) -> list:
    """The airspeed v - w of a vehicle on its track in plane T: along, across, vertical."""
    return [vx - wind_along, -wind_across, vz - wind_vertical]


def crosswind_drag_force(k, vx, vz, wind_along, wind_across, wind_vertical, vector=0.0, ops=ca):
    """||f_D across||, the drag the roll holds (eq. 7): k w_perp^2 (eq. 13) or
    k |v - w| |w_perp| (eq. 2)."""
    if is_per_axis(vector):
        return k * wind_across * wind_across
    air = plane_air(vx, vz, wind_along, wind_across, wind_vertical)
    return ops.fabs(drag_forces(k, air, vector, ops)[1])


def accelerations(
    state: Sequence,
    thrust,
    mass,
    k,
    wind_along,
    wind_vertical,
    ops=ca,
    wind_across=0.0,
    vector=0.0,
):
    """(dv_x/dt, dv_z/dt) of eq. 13 (per-axis drag) or eq. 2 (``vector``)."""
    _, vx, _, vz, theta = state
    if is_per_axis(vector):
        drag_x, drag_z = drag(k, vx, wind_along, ops), drag(k, vz, wind_vertical, ops)
    else:
        air = plane_air(vx, vz, wind_along, wind_across, wind_vertical)
        drag_x, _, drag_z = drag_forces(k, air, vector, ops)
    ax = (thrust * ops.sin(theta) - drag_x) / mass
    az = (thrust * ops.cos(theta) - drag_z) / mass - GRAVITY_MPS2
    return ax, az


def felt_gravity(state: Sequence, thrust, mass, drag_vertical, ops=ca):
    """g + dv_z/dt: the vertical specific force the fluid feels (eq. 11), given the
    vertical drag ``drag_vertical`` (N) of the drag model flown."""
    return (thrust * ops.cos(state[4]) - drag_vertical) / mass


def vertical_drag(k, state: Sequence, wind_along, wind_across, wind_vertical, vector=0.0, ops=ca):
    """f_D vertical at ``state``: eq. 13's k a_z |a_z| or eq. 2's k |v - w| a_z."""
    air = plane_air(state[1], state[3], wind_along, wind_across, wind_vertical)
    return drag_forces(k, air, vector, ops)[2]


def state_derivative(
    state: Sequence,
    theta_ref,
    thrust,
    mass,
    k,
    k_theta,
    wind_along,
    wind_vertical,
    ops=ca,
    wind_across=0.0,
    vector=0.0,
) -> list:
    """dX/dt of eq. 13 (or eq. 2 with ``vector``), with the pitch loop of eq. 6:
    theta' = K_theta (theta_ref - theta)."""
    _, vx, _, vz, theta = state
    ax, az = accelerations(
        state, thrust, mass, k, wind_along, wind_vertical, ops, wind_across, vector
    )
    return [vx, ax, vz, az, k_theta * (theta_ref - theta)]


def rk4_step(derivative: Callable[[list], list], z: list, dt) -> list:
    """One classical Runge-Kutta step of dz/dt = derivative(z) (the F of eq. 16)."""
    k1 = derivative(z)
    k2 = derivative([zi + 0.5 * dt * ki for zi, ki in zip(z, k1, strict=True)])
    k3 = derivative([zi + 0.5 * dt * ki for zi, ki in zip(z, k2, strict=True)])
    k4 = derivative([zi + dt * ki for zi, ki in zip(z, k3, strict=True)])
    return [
        zi + dt / 6.0 * (a + 2.0 * b + 2.0 * c + d)
        for zi, a, b, c, d in zip(z, k1, k2, k3, k4, strict=True)
    ]
