"""Made-up plans with issue 18's parts: a stuck-payload branch, exposure, the conventional drop.

The figures are the tests' inputs; the tests derive what the viewer must show
from them.
"""

from __future__ import annotations

import numpy as np

import schemas

FAILSAFE_SECONDS = 2.0


def branch(plan: schemas.Plan, sink_mps: float) -> list[schemas.TrajectorySample]:
    """The approach of ``plan``, then from its release a branch flown loaded: along the
    release's horizontal velocity, its sink arrested to ``-sink_mps`` then a climb."""
    assert plan.release is not None
    t_rel = plan.release.time_s
    approach = [s for s in plan.trajectory if s.t_s <= t_rel]
    p0 = np.array(approach[-1].position_m)
    v0 = np.array(approach[-1].velocity_mps)
    mass = approach[-1].mass_kg
    out = list(approach)
    for s in np.arange(plan.dt_s, FAILSAFE_SECONDS, plan.dt_s):
        # The sink eases off to -sink_mps over the first half, then turns into a climb.
        vz = -sink_mps * (1.0 - s / FAILSAFE_SECONDS) * 2.0 + 1.0 * s
        z = p0[2] + (-sink_mps * (2.0 * s - s**2 / FAILSAFE_SECONDS) + 0.5 * s**2)
        xy = p0[:2] + v0[:2] * s
        out.append(
            schemas.TrajectorySample(
                t_s=float(t_rel + s),
                stage="failsafe",
                position_m=[float(xy[0]), float(xy[1]), float(z)],
                velocity_mps=[float(v0[0]), float(v0[1]), float(vz)],
                pitch_rad=-0.3,
                pitch_ref_rad=-0.3,
                thrust_n=40.8,
                mass_kg=mass,
            )
        )
    return out


def exposure(
    time_s: float,
    lowest_m: float | None = 4.0,
    peak: float | None = 9.0,
    radius_m: float = 5.0,
    plume_m: float = 15.0,
) -> schemas.Exposure:
    return schemas.Exposure(
        radius_m=radius_m,
        plume_height_m=plume_m,
        time_in_zone_s=time_s,
        lowest_height_m=lowest_m,
        peak_speed_mps=peak,
        entered=time_s > 0.0,
    )


def conventional(plan: schemas.Plan, time_s: float) -> schemas.ConventionalPlan:
    """A conventional drop: the plan's path moved 6 m back along x and 3 m up, slower."""
    samples = [
        s.model_copy(
            update={"position_m": [s.position_m[0] - 6.0, s.position_m[1], s.position_m[2] + 3.0]}
        )
        for s in plan.trajectory
    ]
    k = len(samples) // 2
    # The release's model is not exported by schemas: given as the JSON it is.
    release = {
        "time_s": samples[k].t_s,
        "position_m": samples[k].position_m,
        "velocity_mps": samples[k].velocity_mps,
        "height_above_terrain_m": 9.4,
        "horizontal_distance_m": 7.5,
        "fall_time_s": 1.3,
        "speed_mps": 8.2,
    }
    return schemas.ConventionalPlan.model_validate(
        {
            "status": "optimal",
            "heading_deg": plan.heading_deg,
            "cost": 1.37,
            "duration_s": 6.0,
            "release": release,
            "exposure": exposure(time_s, 6.1, 8.2),
            "peak_speed_mps": 8.2,
            "miss_distance_m": 0.05,
            "trajectory": samples,
        }
    )


def with_safety(
    plan: schemas.Plan,
    survives: bool = True,
    plan_time_s: float = 1.35,
    conventional_time_s: float = 1.24,
    failsafe: bool = True,
    radius_m: float | None = None,
) -> schemas.Plan:
    """``plan`` asked with the failsafe (and the fire zone of ``radius_m``), with its
    branch, its exposure, its conventional drop and the ratio of their times in zone."""
    request = plan.request.model_copy(
        update={
            "safety": schemas.Safety(failsafe="stuck_payload" if failsafe else "none"),
            "fire_zone": schemas.FireZone(radius_m=radius_m),
        }
    )
    assert plan.verification is not None
    failure = plan.verification.release_failure
    if survives:  # the re-flight of the branch keeps off the terrain
        failure = failure.model_copy(
            update={
                "hits_terrain": False,
                "impact_m": None,
                "impact_time_s": None,
                "impact_speed_mps": None,
                "min_clearance_m": 2.7,
            }
        )
    verification = plan.verification.model_copy(
        update={"survives_release_failure": survives, "release_failure": failure}
    )
    return plan.model_copy(
        update={
            "request": request,
            "failsafe_trajectory": branch(plan, sink_mps=1.5) if failsafe else None,
            "verification": verification,
            "exposure": exposure(plan_time_s, radius_m=radius_m or 5.0),
            "conventional": conventional(plan, conventional_time_s),
            "exposure_ratio": conventional_time_s / plan_time_s if plan_time_s > 0 else None,
        }
    )
