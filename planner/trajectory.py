"""The plan sampled at a fixed dt, in ENU, as ground stations and trackers read it."""

from __future__ import annotations

import math

import numpy as np

from planner.manoeuvre import Manoeuvre

DEFAULT_DT_S = 0.02


def sample(plan: Manoeuvre, dt_s: float = DEFAULT_DT_S) -> list[dict]:
    """Samples ``{t_s, stage, position_m, velocity_mps, pitch_rad, pitch_ref_rad,
    thrust_n, mass_kg}`` from 0 to t_f at ``dt_s`` (the last one at t_f)."""
    t_f = plan.final_time
    count = int(math.floor(t_f / dt_s + 1e-9))
    times = [i * dt_s for i in range(count + 1)]
    if t_f - times[-1] > 1e-9:
        times.append(t_f)
    out = []
    for t in times:
        k = plan.interval_at(t)
        x, mass = plan.state_at(t)
        theta_ref, u = plan.controls[k]
        out.append({
            "t_s": float(t),
            "stage": plan.stage_names[k],
            "position_m": plan.to_enu(float(x[0]), float(x[2])),
            "velocity_mps": plan.velocity_enu(float(x[1]), float(x[3])),
            "pitch_rad": float(x[4]),
            "pitch_ref_rad": float(theta_ref),
            "thrust_n": plan.thrust_n(float(u)),
            "mass_kg": float(mass),
        })
    return out


def peak_horizontal_speed(plan: Manoeuvre, samples: list[dict]) -> float:
    speeds = [math.hypot(s["velocity_mps"][0], s["velocity_mps"][1]) for s in samples]
    return float(max(max(speeds), np.abs(plan.states[:, 1]).max()))
