"""The truth model as a simulator: state, command, dt -> the next state, for many flights.

The equations are :mod:`planner.model.airframe`'s (eq. 2's vector drag, the motors'
first-order lag, attitude authority that vanishes with thrust, eq. 6's pitch loop with
its rate limit), here on numpy arrays with one column per flight, and with the motion
across the track that a planar plan leaves out: the roll's lateral force f_y follows its
target by a first-order loop of gain K_theta (as eq. 6 for the pitch), with the same
attitude authority, and the thrust vector of magnitude F leaves ``sqrt(F^2 - f_y^2)`` in
the plane (eq. 7 with the roll's actual force).

State z, shape (9, columns), in the plan's plane T (x_T along, y_T across to the left,
z up)::

    p_x, v_x, p_z, v_z, theta, p_y, v_y, f_y, F

metres, m/s, rad, N (F: the motors' actual total thrust). The API::

    z = initial_state(start, lateral_force, thrust, columns)
    z_next = step(z, dt, command, airframe, inverse_mass, air, flown)

``command`` (:class:`planner.sim.plane.Command`: theta_ref, total thrust, f_y target),
``airframe`` (drag k, K_theta, thrust scale per column), ``inverse_mass`` (1/kg per
column, the step's mean), ``air`` (wind along, across, vertical per column) and
``flown`` (:class:`planner.model.airframe.FlownVehicle`, which parts are on) are held
over the step. With every part off (``FlownVehicle.of(TruthModel.planning(v), v)``) a
step is eq. 13 with eq. 6, the plan's own F.
"""

from __future__ import annotations

import numpy as np

from planner.model.airframe import FlownVehicle, authority, pitch_rate, thrust_response
from planner.model.constants import GRAVITY_MPS2
from planner.model.dynamics import AIRSPEED_FLOOR_M2_S2, drag_forces
from planner.sim.plane import Air, Airframe, Command

STATE_ROWS = 9
THRUST_ROW = 8
"""The motors' actual total thrust (N): the last row of z."""
IN_PLANE = slice(0, 5)


def initial_state(
    start: np.ndarray, lateral_force: np.ndarray, thrust: np.ndarray, columns: int
) -> np.ndarray:
    """z at the start (9, columns): the planned in-plane ``start`` (5,), on the track at
    rest across it, the roll holding ``lateral_force`` and the motors at ``thrust`` (N,
    per column or one value)."""
    z = np.zeros((STATE_ROWS, columns))
    z[IN_PLANE] = np.asarray(start)[:, None]
    z[7] = lateral_force
    z[THRUST_ROW] = thrust
    return z


def derivative(
    z: np.ndarray,
    thrust: np.ndarray,
    command: Command,
    airframe: Airframe,
    inverse_mass: np.ndarray,
    air: Air,
    flown: FlownVehicle,
) -> np.ndarray:
    """dz/dt of rows 0-7 at the motors' ``thrust`` F (N), the command held (8, columns)."""
    _, vx, _, vz, theta, _, vy, f_y = z[:8]
    k = airframe.drag_k
    airspeed = [vx - air.along, vy - air.across, vz - air.vertical]
    drag_x, drag_y, drag_z = _drag(k, airspeed, flown.drag_vector)
    in_plane = np.sqrt(np.maximum(thrust * thrust - f_y * f_y, 0.0))
    share = _authority(thrust, flown.authority_thrust_n)
    gain = airframe.pitch_gain
    lateral_target = airframe.thrust_scale * command.lateral_force
    return np.array(
        [
            vx,
            (in_plane * np.sin(theta) - drag_x) * inverse_mass,
            vz,
            (in_plane * np.cos(theta) - drag_z) * inverse_mass - GRAVITY_MPS2,
            pitch_rate(command.theta_ref, theta, gain, flown.pitch_rate_max, share, ops=np),
            vy,
            (f_y - drag_y) * inverse_mass,
            share * gain * (lateral_target - f_y),
        ]
    )


def _drag(k: np.ndarray, air: list, vector) -> list:
    """:func:`planner.model.dynamics.drag_forces` on arrays, the same numbers in fewer
    operations for eq. 2 (``vector`` 1: k a_i |v - w|, the per-axis term's factor 0
    dropped) and eq. 13 (0); the Monte Carlo spends most of its time here."""
    if isinstance(vector, float | int) and vector == 1:
        a0, a1, a2 = air
        speed = np.sqrt(a0 * a0 + a1 * a1 + a2 * a2 + AIRSPEED_FLOOR_M2_S2)
        return [k * a * speed for a in air]
    return drag_forces(k, air, vector, ops=np)


def _authority(thrust: np.ndarray, authority_thrust) -> np.ndarray:
    """:func:`planner.model.airframe.authority` on arrays, without its select for a plain
    ``authority_thrust`` (the same numbers)."""
    if not isinstance(authority_thrust, float | int):
        return authority(thrust, authority_thrust, ops=np)
    if authority_thrust > 0.0:
        return np.fmin(np.fmax(thrust / max(authority_thrust, 1e-12), 0.0), 1.0)
    return 1.0 + 0.0 * thrust


def step(
    z: np.ndarray,
    dt: float,
    command: Command,
    airframe: Airframe,
    inverse_mass: np.ndarray,
    air: Air,
    flown: FlownVehicle,
) -> np.ndarray:
    """The flights one step on, the command and the air held over it (one RK4 step of
    rows 0-7; the motors' thrust by its lag's exact solution, so a step longer than the
    time constant stays exact).

    The motors give ``thrust_scale`` times the commanded thrust, in whichever direction
    the attitude points it (so the roll's force scales alike).
    """
    target = airframe.thrust_scale * command.thrust
    tau = flown.motor_time_constant_s
    start = z[THRUST_ROW] if tau > 0.0 else target

    # The lag's thrust at the RK4 stages' three times (the middle one serves two stages).
    thrust = {t: thrust_response(start, target, t, tau, ops=np) for t in (0.0, 0.5 * dt, dt)}

    def rhs(state: np.ndarray, elapsed: float) -> np.ndarray:
        return derivative(state, thrust[elapsed], command, airframe, inverse_mass, air, flown)

    x = z[:8]
    k1 = rhs(x, 0.0)
    k2 = rhs(x + (0.5 * dt) * k1, 0.5 * dt)
    k3 = rhs(x + (0.5 * dt) * k2, 0.5 * dt)
    k4 = rhs(x + dt * k3, dt)
    out = np.empty_like(z)
    out[:8] = x + (dt / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
    out[THRUST_ROW] = thrust[dt]
    return out
