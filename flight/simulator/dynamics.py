"""The vehicle in 3D: the planner's model of eqs. 2, 6 and 13 out of the plane, behind one function.

State x = (p (3), v (3), tau (2)), NED about the EKF origin: position, velocity
and the tilt vector tau (north, east; rad), whose length is the thrust's angle
from the vertical and whose direction is where it leans. The thrust points
along ``thrust_direction(tau)``; the tilt follows its reference as eq. 6's
pitch loop, ``tau' = K_theta (tau_ref - tau)``, so in the plane of a plan
(tau = theta x_T) this is eq. 6 itself, and the accelerations are eq. 13's:

    m v' = f u(tau) - D(v - w) + m g (0, 0, 1)

with the drag D of eq. 2, ``k |v - w| (v - w)`` (the paper's physics; its
planning model, eq. 13, takes it per axis: ``drag_law="per_axis"`` is
:func:`planner.model.dynamics.drag` on each axis). Thrust f is the control, as
in eq. 13. :func:`step` is the one entry point: a truth model of higher
fidelity (``planner.sim``'s, when it lands) plugs in as another function of the
same signature (:data:`VehicleModel`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from planner.model.constants import GRAVITY_MPS2
from planner.model.dynamics import drag

STATE_SIZE = 8
DOWN = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class Airframe:
    """k = rho C_D A (kg/m, eq. 2), K_theta (1/s, eq. 6), all motors' thrust (N)."""

    drag_k_kg_per_m: float = 0.17
    pitch_gain_per_s: float = 4.0
    max_thrust_n: float = 51.0
    drag_law: str = "vector"


@dataclass(frozen=True)
class Command:
    """What the attitude and motors are asked: total thrust (N), tilt reference (north, east)."""

    thrust_n: float
    tilt_ref: np.ndarray


VehicleModel = Callable[[np.ndarray, Command, float, float, np.ndarray, Airframe], np.ndarray]
"""``step(x, command, dt, mass_kg, wind_ned, airframe) -> x``: one step of a vehicle model."""


def thrust_direction(tilt: np.ndarray) -> np.ndarray:
    """The unit thrust vector (NED, pointing up) of a tilt vector (north, east)."""
    angle = math.hypot(float(tilt[0]), float(tilt[1]))
    if angle < 1e-12:
        return -DOWN.copy()
    s = math.sin(angle) / angle
    return np.array([s * tilt[0], s * tilt[1], -math.cos(angle)])


def drag_force(v: np.ndarray, wind: np.ndarray, airframe: Airframe) -> np.ndarray:
    """D of eq. 2 (``vector``) or eq. 13's per-axis form (``per_axis``), N, NED."""
    k = airframe.drag_k_kg_per_m
    if airframe.drag_law == "per_axis":
        return np.asarray(drag(k, v, wind, ops=np), dtype=float)
    air = v - wind
    return k * float(np.linalg.norm(air)) * air


def derivative(
    x: np.ndarray, command: Command, mass_kg: float, wind: np.ndarray, airframe: Airframe
) -> np.ndarray:
    """dx/dt of eqs. 6 and 13 (with eq. 2's drag) in 3D."""
    v, tilt = x[3:6], x[6:8]
    force = command.thrust_n * thrust_direction(tilt) - drag_force(v, wind, airframe)
    a = force / mass_kg + GRAVITY_MPS2 * DOWN
    tilt_rate = airframe.pitch_gain_per_s * (command.tilt_ref - tilt)
    return np.concatenate([v, a, tilt_rate])


def step(
    x: np.ndarray,
    command: Command,
    dt: float,
    mass_kg: float,
    wind: np.ndarray,
    airframe: Airframe,
) -> np.ndarray:
    """One RK4 step (the F of eq. 16) with the command, mass and wind held over it."""

    def rhs(s: np.ndarray) -> np.ndarray:
        return derivative(s, command, mass_kg, wind, airframe)

    k1 = rhs(x)
    k2 = rhs(x + 0.5 * dt * k1)
    k3 = rhs(x + 0.5 * dt * k2)
    k4 = rhs(x + dt * k3)
    return x + dt / 6.0 * (k1 + 2.0 * (k2 + k3) + k4)


def euler_angles(tilt: np.ndarray, yaw_rad: float) -> tuple[float, float]:
    """(roll, pitch) in rad, aerospace convention (ZYX, pitch up positive), of a tilt and yaw.

    The thrust is the body's -z axis: with ``a``, ``b``, ``c`` its forward, right and up
    components in the yawed frame, ``a = -sin(pitch) cos(roll)``, ``b = sin(roll)``,
    ``c = cos(pitch) cos(roll)``.
    """
    u = thrust_direction(tilt)
    cy, sy = math.cos(yaw_rad), math.sin(yaw_rad)
    forward = cy * u[0] + sy * u[1]
    right = -sy * u[0] + cy * u[1]
    roll = math.asin(max(-1.0, min(1.0, right)))
    pitch = math.atan2(-forward, -u[2])
    return roll, pitch


def thrust_direction_of(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """The unit thrust vector (NED, up) of ATTITUDE's roll, pitch and yaw: the inverse above."""
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    forward, right, up = -sp * cr, sr, cp * cr
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array([cy * forward - sy * right, sy * forward + cy * right, -up])
