"""The multicopter without payload: mass, thrust, drag, pitch loop and the flight stack's
limits on them (eqs. 2, 6, 7, 13)."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Vehicle:
    """The multicopter without payload.

    Attributes
    ----------
    mass_kg : m_UAV.
    max_thrust_n : all motors at full power.
    usable_thrust_fraction : share of the maximum the plan may use (paper: 0.8).
    drag_k_kg_per_m : lumped drag k = rho C_D A of eqs. 2 and 13.
    pitch_gain_per_s : K_theta of the pitch loop, eq. 6.
    min_thrust_fraction : the least collective thrust as a share of the maximum (PX4's
        MPC_THR_MIN, 0.12): below it the rotors lose their attitude torque.
    max_pitch_rate_deg_per_s : the largest pitch rate K_theta (theta_ref - theta) of eq. 6
        the attitude controller allows (PX4's MC_PITCHRATE_MAX, 220 deg/s).
    drag_model : the drag the plan is made with: ``"per_axis"`` (eq. 13, the paper's
        planning model) or ``"vector"`` (eq. 2, the paper's physics).
    """

    mass_kg: float = 3.02
    max_thrust_n: float = 51.0
    usable_thrust_fraction: float = 0.8
    drag_k_kg_per_m: float = 0.17
    pitch_gain_per_s: float = 4.0
    min_thrust_fraction: float = 0.12
    max_pitch_rate_deg_per_s: float = 220.0
    drag_model: str = "vector"

    @property
    def usable_thrust_n(self) -> float:
        """f_th bar: the thrust the plan may command."""
        return self.max_thrust_n * self.usable_thrust_fraction

    @property
    def min_thrust_n(self) -> float:
        """The total thrust the plan may not go below (the flight stack's floor)."""
        return self.max_thrust_n * self.min_thrust_fraction

    @property
    def max_pitch_rate_rad_s(self) -> float:
        """The pitch-rate limit of eq. 6 in rad/s."""
        return math.radians(self.max_pitch_rate_deg_per_s)
