"""Synthetic plans for the flight-stack tests: a dive, a release, a climb, in closed form.

Positions are the integral of the velocities, so kinematic checks have an
exact answer; no solver is needed.
"""

from __future__ import annotations

import math


def dive_plan(
    duration_s: float = 3.0,
    release_s: float = 1.37,
    end_of_flow_s: float | None = None,
    heading_deg: float = 60.0,
    dt_s: float = 0.02,
    descent_mps: float = 10.0,
) -> dict:
    """A plan dict with the fields the exports read: heading, release, trajectory."""
    psi = math.radians(heading_deg)
    n = int(round(duration_s / dt_s)) + 1

    def state(t: float) -> tuple[list[float], list[float]]:
        speed = 4.0 + 2.0 * t  # along x_T, accelerating at 2 m/s^2
        s_along = -40.0 + 4.0 * t + t * t
        vz = -descent_mps * math.sin(math.pi * t / duration_s)
        z = 25.0 - descent_mps * duration_s / math.pi * (1 - math.cos(math.pi * t / duration_s))
        position = [s_along * math.sin(psi), s_along * math.cos(psi), z]
        return position, [speed * math.sin(psi), speed * math.cos(psi), vz]

    samples = []
    for k in range(n):
        t = k * dt_s
        stage = "approach" if t < release_s else "recovery"
        position, velocity = state(t)
        samples.append(
            {
                "t_s": round(t, 9),
                "stage": stage,
                "position_m": position,
                "velocity_mps": velocity,
                "pitch_rad": 1.43 * math.sin(math.pi * t / duration_s),
                "pitch_ref_rad": 1.43 * math.sin(math.pi * t / duration_s),
                "thrust_n": 38.0,
                "mass_kg": 3.87 if t < release_s else 3.02,
            }
        )
    end = release_s if end_of_flow_s is None else end_of_flow_s
    release_position, release_velocity = state(release_s)
    return {
        "id": "f" * 32,
        "status": "optimal",
        "heading_deg": heading_deg,
        "dt_s": dt_s,
        "release": {
            "time_s": release_s,
            "end_time_s": end,
            "position_m": release_position,
            "velocity_mps": release_velocity,
        },
        "request": {},
        "trajectory": samples,
    }
