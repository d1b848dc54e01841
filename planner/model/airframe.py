"""The truth model: the vehicle as it flies, beside the planning model of eqs. 6 and 13.

The plan is made with eq. 13 (or eq. 2, ``vehicle.drag_model``) and eq. 6 as the paper
states them. A multicopter flies a little differently, and each difference is a part of
this model, switchable in :class:`TruthModel` (the request's ``truth_model``):

- **drag** ``"vector"``: eq. 2, the paper's own physics, ``k |v - w| (v - w)`` over the
  whole airspeed (along, across and vertical); ``"per_axis"`` is eq. 13's
  ``k (v_i - w_i) |v_i - w_i|``. The planning model of eq. 13 is the paper's
  simplification of eq. 2 (its section IV).
- **motor response**: the thrust follows its command by a first-order lag,
  ``F' = (F_cmd - F) / tau``, integrated exactly over each step (the command is held).
  Default tau = 0.025 s: the rotor time constant of PX4's Gazebo x500 model
  (PX4-gazebo-models, ``models/x500/model.sdf``: ``timeConstantUp`` 0.0125 s,
  ``timeConstantDown`` 0.025 s; one constant both ways, the slower), a vehicle with the
  paper's thrust per rotor (8.5 N). 0 gives the thrust at once, as eq. 13 does.
- **attitude authority**: a multicopter turns by thrust differences between its rotors,
  so its attitude torque vanishes with the collective thrust. PX4 says so of
  ``MPC_THR_MIN`` ("too low thrust leads to loss of roll/pitch/yaw torque control
  authority"). The attitude loops' rates are scaled by ``min(F / F_a, 1)``, full
  authority at and above ``F_a = authority_thrust_fraction * max_thrust_n`` (default
  0.12, PX4's ``MPC_THR_MIN`` default: above it the stack keeps authority), none at zero
  thrust; 0 gives full authority at any thrust, as eq. 6 does.
- **pitch-rate limit**: eq. 6's ``K_theta (theta_ref - theta)`` saturates at the
  attitude controller's limit (``vehicle.max_pitch_rate_deg_per_s``, PX4's
  ``MC_PITCHRATE_MAX``); off, eq. 6 as printed.

The functions take plain floats, CasADi symbols or numpy arrays (``ops``), like
:mod:`planner.model.dynamics`: the verifier's compiled steps and the Monte Carlo's
vectorised vehicle (:mod:`planner.sim.truth`) fly the same equations.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import casadi as ca
import numpy as np

from planner.model.constants import GRAVITY_MPS2
from planner.model.dynamics import drag_forces, plane_air
from planner.model.vehicle import Vehicle

MOTOR_TIME_CONSTANT_S = 0.025
"""s: PX4's Gazebo x500 rotor model, timeConstantDown (its timeConstantUp is 0.0125 s)."""
AUTHORITY_THRUST_FRACTION = 0.12
"""Share of the motors' maximum below which the attitude torque fades (PX4 MPC_THR_MIN)."""
NO_RATE_LIMIT = 1e6
"""rad/s: a pitch-rate limit that never binds (the limit switched off)."""


@dataclass(frozen=True)
class TruthModel:
    """Which parts of the truth model a flight flies (module docstring for each)."""

    drag: str = "vector"
    motor_time_constant_s: float = MOTOR_TIME_CONSTANT_S
    authority_thrust_fraction: float = AUTHORITY_THRUST_FRACTION
    pitch_rate_limit: bool = True

    @classmethod
    def planning(cls, vehicle: Vehicle) -> TruthModel:
        """The planning model itself: the plan's drag, instant thrust, eq. 6 as printed."""
        return cls(vehicle.drag_model, 0.0, 0.0, False)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class FlownVehicle:
    """The truth model's numbers for one vehicle, as the flight functions read them (plain
    numbers, or the compiled re-flight's CasADi inputs by the same names).

    drag_vector : 1 eq. 2, 0 eq. 13; motor_time_constant_s : tau (0: instant);
    authority_thrust_n : F_a (0: full authority at any thrust); pitch_rate_max : rad/s
    (:data:`NO_RATE_LIMIT` when the limit is off).
    """

    drag_vector: Any
    motor_time_constant_s: Any
    authority_thrust_n: Any
    pitch_rate_max: Any

    @classmethod
    def of(cls, model: TruthModel, vehicle: Vehicle) -> FlownVehicle:
        return cls(
            1.0 if model.drag == "vector" else 0.0,
            model.motor_time_constant_s,
            model.authority_thrust_fraction * vehicle.max_thrust_n,
            vehicle.max_pitch_rate_rad_s if model.pitch_rate_limit else NO_RATE_LIMIT,
        )


def _where(condition, yes, no, ops):
    """``yes`` where ``condition``, else ``no``, for floats, symbols and arrays alike."""
    if ops is np:
        return np.where(condition, yes, no)
    if isinstance(condition, bool | np.bool_):
        return yes if condition else no
    return ca.if_else(condition, yes, no)


def thrust_response(start, command, elapsed, tau, ops=ca):
    """The thrust ``elapsed`` seconds after ``start`` under a held ``command``: the
    first-order lag's exact solution, ``command + (start - command) exp(-elapsed / tau)``;
    tau 0 is the command itself."""
    decay = ops.exp(-elapsed / ops.fmax(tau, 1e-12))
    return _where(tau > 0.0, command + (start - command) * decay, command, ops)


def authority(thrust, authority_thrust, ops=ca):
    """min(F / F_a, 1): the share of its attitude torque the vehicle has at thrust F (1 for
    F_a 0: authority at any thrust)."""
    share = ops.fmin(ops.fmax(thrust / ops.fmax(authority_thrust, 1e-12), 0.0), 1.0)
    return _where(authority_thrust > 0.0, share, 1.0 + 0.0 * thrust, ops)


def pitch_rate(theta_ref, theta, k_theta, rate_max, share, ops=ca):
    """theta' of eq. 6, K_theta (theta_ref - theta), saturated at +-``rate_max`` and scaled
    by the attitude authority ``share``."""
    wanted = k_theta * (theta_ref - theta)
    return share * ops.fmin(ops.fmax(wanted, -rate_max), rate_max)


def planar_derivative(
    x: Sequence, theta_ref, thrust, mass, k, k_theta, wind: Sequence, flown, ops=ca
) -> list:
    """dX/dt of the truth model in plane T with the track held: the roll holds the whole
    crosswind drag (eq. 2's grows with the airspeed), the rest of the thrust ``thrust``
    (total, N) stays in the plane (eq. 7); ``wind`` = (along, across, vertical); ``flown``
    a :class:`FlownVehicle` (numbers or symbols by the same names)."""
    _, vx, _, vz, theta = x
    drag_x, drag_y, drag_z = drag_forces(k, plane_air(vx, vz, *wind), flown.drag_vector, ops)
    in_plane = ops.sqrt(ops.fmax(thrust * thrust - drag_y * drag_y, 0.0))
    share = authority(thrust, flown.authority_thrust_n, ops)
    return [
        vx,
        (in_plane * ops.sin(theta) - drag_x) / mass,
        vz,
        (in_plane * ops.cos(theta) - drag_z) / mass - GRAVITY_MPS2,
        pitch_rate(theta_ref, theta, k_theta, flown.pitch_rate_max, share, ops),
    ]


def timed_rk4_step(derivative: Callable[[list, Any], list], z: list, dt) -> list:
    """One classical RK4 step of dz/dt = derivative(z, s), s the time into the step (the
    motor's thrust is a known function of it)."""
    k1 = derivative(z, 0.0)
    k2 = derivative([zi + 0.5 * dt * ki for zi, ki in zip(z, k1, strict=True)], 0.5 * dt)
    k3 = derivative([zi + 0.5 * dt * ki for zi, ki in zip(z, k2, strict=True)], 0.5 * dt)
    k4 = derivative([zi + dt * ki for zi, ki in zip(z, k3, strict=True)], dt)
    return [
        zi + dt / 6.0 * (a + 2.0 * b + 2.0 * c + d)
        for zi, a, b, c, d in zip(z, k1, k2, k3, k4, strict=True)
    ]
