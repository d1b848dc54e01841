"""A multicopter position and velocity controller with thrust and tilt limits, as stacks cascade it.

PX4's ``mc_pos_control`` (``PositionControl.cpp``) and ArduPilot's
``AC_PosControl`` share the cascade this follows: the position error through a P
gain to a velocity setpoint plus the velocity feed-forward, clamped to the
velocity limits; the velocity error through a PI gain to an acceleration
setpoint plus the acceleration feed-forward; the acceleration to a thrust vector
by the hover thrust (``mc_hover_thrust_estimator``: an estimate of the mass that
converges in about half a second, here a first-order filter on the true mass),
the tilt limited keeping the vertical thrust (``ControlMath::limitTilt``), the
collective thrust clamped between its floor and ceiling with the vertical part
first but for a horizontal margin (``PositionControl::_velocityControl``,
``MPC_THR_XY_MARG`` 0.3 of full; ArduPilot's own thrust mix is approximated by the
same margin). Gains are PX4's defaults
(``MPC_XY_P`` 0.95, ``MPC_Z_P`` 1.0, ``MPC_XY_VEL_P_ACC`` 1.8, ``MPC_Z_VEL_P_ACC``
4.0, ``MPC_XY_VEL_I_ACC`` 0.4, ``MPC_Z_VEL_I_ACC`` 2.0). Unlike either stack, the
drag of the vehicle's own airspeed (still air) is fed forward with its k: their
integrators take it up more slowly, and this controller stands for a tuned one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from flight.simulator.dynamics import Airframe, Command, drag_force
from planner.model.constants import GRAVITY_MPS2

GRAVITY_NED = np.array([0.0, 0.0, GRAVITY_MPS2])
VANISHING = 0.02
"""Below this share of the full thrust the thrust vector's direction is noise."""


@dataclass(frozen=True)
class Setpoint:
    """SET_POSITION_TARGET_LOCAL_NED's fields that its type_mask uses (None: ignored), NED."""

    position: np.ndarray | None = None
    velocity: np.ndarray | None = None
    acceleration: np.ndarray | None = None
    yaw_rad: float | None = None


@dataclass(frozen=True)
class Limits:
    """The stack's caps: tilt (rad), collective thrust (N), velocities (m/s), accelerations."""

    tilt_max_rad: float
    thrust_min_n: float
    thrust_max_n: float
    speed_xy_mps: float
    speed_up_mps: float
    speed_down_mps: float
    accel_xy_mps2: float = math.inf
    accel_z_mps2: float = math.inf
    xy_margin_n: float = 0.0
    """Thrust kept for horizontal control when the vertical saturates (PX4 MPC_THR_XY_MARG)."""


@dataclass(frozen=True)
class Gains:
    pos_xy: float = 0.95
    pos_z: float = 1.0
    vel_xy: float = 1.8
    vel_z: float = 4.0
    vel_i_xy: float = 0.4
    vel_i_z: float = 2.0
    hover_time_constant_s: float = 0.5


@dataclass
class PositionController:
    """The cascade's state: the velocity integrator and the hover thrust's mass estimate."""

    airframe: Airframe
    mass_estimate_kg: float
    gains: Gains = field(default_factory=Gains)
    integral: np.ndarray = field(default_factory=lambda: np.zeros(3))
    last_tilt: np.ndarray = field(default_factory=lambda: np.zeros(2))

    def command(
        self, sp: Setpoint, x: np.ndarray, limits: Limits, mass_kg: float, dt: float
    ) -> Command:
        """Thrust and tilt reference for the setpoint ``sp`` from the state ``x``.

        Below the thrust floor the feedback's few newtons would point a thrust vector of
        almost nothing anywhere (the paper's dive pitches over with no thrust): the
        floor's thrust then goes along the feed-forward's direction alone, the plan's.
        """
        self.mass_estimate_kg += (mass_kg - self.mass_estimate_kg) * min(
            1.0, dt / self.gains.hover_time_constant_s
        )
        drag = drag_force(x[3:6], np.zeros(3), self.airframe)
        force = self.mass_estimate_kg * (self._acceleration(sp, x, limits, dt) - GRAVITY_NED) + drag
        floor = max(limits.thrust_min_n, VANISHING * self.airframe.max_thrust_n)
        if float(np.linalg.norm(force)) < floor:
            ff = np.zeros(3) if sp.acceleration is None else np.asarray(sp.acceleration, float)
            planned = self.mass_estimate_kg * (ff - GRAVITY_NED) + drag
            if float(np.linalg.norm(planned)) < VANISHING * self.airframe.max_thrust_n:
                command = Command(limits.thrust_min_n, self.last_tilt.copy())
            else:
                command = _limited(planned / np.linalg.norm(planned) * floor, limits)
        else:
            command = _limited(force, limits)
        self.last_tilt = command.tilt_ref
        return command

    def _acceleration(self, sp: Setpoint, x: np.ndarray, limits: Limits, dt: float) -> np.ndarray:
        g = self.gains
        p, v = x[:3], x[3:6]
        acc = np.zeros(3) if sp.acceleration is None else np.array(sp.acceleration, float)
        if sp.position is None and sp.velocity is None:
            self.integral[:] = 0.0
            return acc
        v_sp = np.zeros(3) if sp.velocity is None else np.array(sp.velocity, float)
        if sp.position is not None:
            error = np.asarray(sp.position, float) - p
            v_sp = v_sp + np.array([g.pos_xy, g.pos_xy, g.pos_z]) * error
        v_sp = _clamp_velocity(v_sp, limits)
        v_error = v_sp - v
        self.integral = np.clip(self.integral + v_error * dt, -2.0, 2.0)
        acc = acc + np.array([g.vel_xy, g.vel_xy, g.vel_z]) * v_error
        acc = acc + np.array([g.vel_i_xy, g.vel_i_xy, g.vel_i_z]) * self.integral
        horizontal = math.hypot(acc[0], acc[1])
        if horizontal > limits.accel_xy_mps2:
            acc[:2] *= limits.accel_xy_mps2 / horizontal
        acc[2] = float(np.clip(acc[2], -limits.accel_z_mps2, limits.accel_z_mps2))
        return acc


def _clamp_velocity(v: np.ndarray, limits: Limits) -> np.ndarray:
    """The velocity setpoint within MPC_XY_VEL_MAX / MPC_Z_VEL_MAX_UP/DN (or WPNAV_SPEED*)."""
    out = v.copy()
    horizontal = math.hypot(out[0], out[1])
    if horizontal > limits.speed_xy_mps:
        out[:2] *= limits.speed_xy_mps / horizontal
    out[2] = float(np.clip(out[2], -limits.speed_up_mps, limits.speed_down_mps))
    return out


def _limited(force: np.ndarray, limits: Limits) -> Command:
    """The thrust vector within the tilt limit (vertical kept) and the thrust's floor and
    ceiling: the vertical first, but for a horizontal margin (PX4's
    ``PositionControl::_velocityControl``: "Prioritize vertical control while keeping a
    horizontal margin"); the tilt reference of its direction."""
    up = max(-float(force[2]), 1e-6)
    horizontal = force[:2].copy()
    h = float(np.linalg.norm(horizontal))
    max_h = up * math.tan(limits.tilt_max_rad)
    if h > max_h:
        horizontal *= max_h / h
        h = max_h
    kept = min(h, limits.xy_margin_n)
    up = min(up, math.sqrt(max(limits.thrust_max_n**2 - kept**2, 0.0)))
    room = math.sqrt(max(limits.thrust_max_n**2 - up**2, 0.0))
    if h > room:
        horizontal *= room / h
        h = room
    thrust = math.hypot(up, h)
    if thrust < limits.thrust_min_n:
        scale = limits.thrust_min_n / max(thrust, 1e-9)
        up, horizontal, thrust = up * scale, horizontal * scale, limits.thrust_min_n
    angle = math.atan2(h, up)
    tilt = np.zeros(2) if h < 1e-9 else horizontal / h * angle
    return Command(thrust, tilt)
