"""Hand-made plans for the viewer's unit tests (no service, no planner).

``make_plan`` builds a made-up but physically plausible dive-release-recover
manoeuvre that validates as :class:`schemas.Plan`: the release state is
chosen so the ideal ballistic payload reaches the target, the stages follow
each other in time, and the stuck-payload path ends on the terrain. The tests
derive their expectations from these inputs, never from the viewer's code.
"""

from __future__ import annotations

import math

import numpy as np

import schemas

G = 9.80665


def hermite(p0, v0, p1, v1, duration, t):
    """Cubic Hermite position and velocity between two states, at times t in [0, duration]."""
    s = np.asarray(t) / duration
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    p = h00 * p0 + h10 * duration * v0 + h01 * p1 + h11 * duration * v1
    d00, d10 = (6 * s**2 - 6 * s), (3 * s**2 - 4 * s + 1)
    d01, d11 = (-6 * s**2 + 6 * s), (3 * s**2 - 2 * s)
    v = (d00 * p0 + d01 * p1) / duration + d10 * v0 + d11 * v1
    return p, v


def _abort_gate(samples, r, t_s: float) -> schemas.AbortGate:
    """The abort gate at the sample nearest ``t_s`` of the approach (made up: the tests of
    the viewer read where it is, not whether a pull-out from there would keep h_min)."""
    sample = min(samples, key=lambda s: abs(s.t_s - t_s))
    p = np.asarray(sample.position_m)
    height = float(p[2] - r @ p[:2])
    return schemas.AbortGate(
        time_s=sample.t_s,
        height_m=height,
        position_m=list(p),
        pull_out_min_clearance_m=3.5,
    )


def envelope(vehicle: schemas.Vehicle, payload_kg: float) -> schemas.EnvelopeResponse:
    """Eqs. 3-5 for the loaded and the unloaded vehicle."""
    f = vehicle.max_thrust_n * vehicle.usable_thrust_fraction

    def figures(mass):
        tw = f / (mass * G)
        theta = math.acos(1 / tw) if tw > 1 else None
        v_nd = math.sqrt(f * math.sin(theta) / vehicle.drag_k_kg_per_m) if theta else None
        return schemas.EnvelopeFigures(
            mass_kg=mass,
            thrust_to_weight=tw,
            theta_nd_rad=theta,
            theta_nd_deg=None if theta is None else math.degrees(theta),
            v_nd_mps=v_nd,
            v_max_mps=math.sqrt(f / vehicle.drag_k_kg_per_m),
        )

    return schemas.EnvelopeResponse(
        usable_thrust_n=f,
        loaded=figures(vehicle.mass_kg + payload_kg),
        unloaded=figures(vehicle.mass_kg),
        note="made up for the viewer's tests",
    )


def _plane(heading_deg: float, grade_percent: float, uphill_bearing_deg: float):
    """x_T, the terrain's gradient vector r and the rise per metre along x_T."""
    x_t = np.array([math.sin(math.radians(heading_deg)), math.cos(math.radians(heading_deg))])
    r = (
        grade_percent
        / 100
        * np.array(
            [math.sin(math.radians(uphill_bearing_deg)), math.cos(math.radians(uphill_bearing_deg))]
        )
    )
    return x_t, r, float(x_t @ r)


def _stages(release_model, fall_time_s, release_velocity_t, rise, t_app, t_rec, dt, entry):
    """Each stage's (name, times, x, v_x, z, v_z) in the plane, the release point (first
    parcel on the target: p + v t_ff = 0 and z + v_z t - g t^2/2 = 0), the release stage's
    length and the recovery's start time."""
    vx, vz = release_velocity_t
    x_rel = -vx * fall_time_s
    z_rel = -vz * fall_time_s + 0.5 * G * fall_time_s**2
    t_rel_len = 0.0 if release_model == "immediate" else 0.4
    t_grid_app = np.arange(0.0, t_app, dt)
    px, pvx = hermite(entry[0], 0.0, x_rel, vx, t_app, t_grid_app)
    pz, pvz = hermite(entry[1], 0.0, z_rel, vz, t_app, t_grid_app)
    stages = [("approach", t_grid_app, px, pvx, pz, pvz)]
    t0 = t_app
    if t_rel_len > 0:
        t_grid = np.arange(0.0, t_rel_len, dt)
        stages.append(
            (
                "release",
                t0 + t_grid,
                x_rel + vx * t_grid,
                np.full_like(t_grid, vx),
                z_rel + vz * t_grid,
                np.full_like(t_grid, vz),
            )
        )
        t0 += t_rel_len
        x_end, z_end = x_rel + vx * t_rel_len, z_rel + vz * t_rel_len
    else:
        stages.append(("release", np.array([t0]), [x_rel], [vx], [z_rel], [vz]))
        t0 += dt
        x_end, z_end = x_rel + vx * dt, z_rel + vz * dt
    t_grid = np.arange(0.0, t_rec + dt / 2, dt)
    rx, rvx = hermite(x_end, vx, x_end + 20.0, 4.0, t_rec, t_grid)
    rz, rvz = hermite(z_end, vz, z_end + 6.0 + rise * 20.0, 1.0, t_rec, t_grid)
    stages.append(("recovery", t0 + t_grid, rx, rvx, rz, rvz))
    return stages, (x_rel, z_rel), t_rel_len, t0


def _samples(stages, enu, vehicle, payload_kg, t_rel, t_end) -> list[schemas.TrajectorySample]:
    """The trajectory's samples: the payload aboard until the release, then poured out."""
    m_full = vehicle.mass_kg + payload_kg
    samples = []
    for name, ts, xs, vxs, zs, vzs in stages:
        for t, x, v_x, z, v_z in zip(ts, xs, vxs, zs, vzs, strict=True):
            if t < t_rel:
                mass = m_full
            elif t_end > t_rel and t < t_end:
                mass = m_full - payload_kg * (t - t_rel) / (t_end - t_rel)
            else:
                mass = vehicle.mass_kg
            pitch = 0.6 * math.tanh((t_rel - t) / 1.5)
            samples.append(
                schemas.TrajectorySample(
                    t_s=float(t),
                    stage=name,
                    position_m=enu(x, z),
                    velocity_mps=enu(v_x, v_z),
                    pitch_rad=pitch,
                    pitch_ref_rad=pitch * 1.1,
                    thrust_n=40.8,
                    mass_kg=float(mass),
                )
            )
    return samples


def _stuck_path(rel_p, rel_v, r, t_rel, hits_terrain, enu, release_xz, vx):
    """The stuck path: diving straight along the release velocity until the terrain, or
    (``hits_terrain`` false) a climb that clears it."""
    if hits_terrain:
        # Height above terrain h(s) = z + v_z s - r.(p_xy + v_xy s) reaches 0 at:
        s_hit = -(rel_p[2] - r @ rel_p[:2]) / (rel_v[2] - r @ rel_v[:2])
        impact = rel_p + rel_v * s_hit
        # Sampled at 0.05 s; the last sample lies past the ground, as a real integrator's may.
        path = [list(rel_p + rel_v * s) for s in np.arange(0.0, s_hit + 0.05, 0.05)]
        return schemas.ReleaseFailure(
            hits_terrain=True,
            impact_m=list(impact),
            impact_time_s=float(t_rel + s_hit),
            impact_speed_mps=float(np.linalg.norm(rel_v)),
            min_clearance_m=0.0,
            path_m=path,
        )
    x_rel, z_rel = release_xz
    path = [enu(x_rel + vx * s, z_rel + 2.0 * s) for s in np.arange(0.0, 2.0, 0.05)]
    return schemas.ReleaseFailure(
        hits_terrain=False,
        impact_m=None,
        impact_time_s=None,
        impact_speed_mps=None,
        min_clearance_m=4.2,
        path_m=path,
    )


def _release_and_footprint(release_model, payload_kg, t_rel_len, x_t, r):
    """The request's release model and, for a gradual one, a footprint of six parcels."""
    if release_model == "immediate":
        return schemas.ImmediateRelease(), None
    release = schemas.PumpRelease(flow_kg_per_s=payload_kg / t_rel_len)
    parcels = [[0.4 * i * x_t[0], 0.4 * i * x_t[1], 0.0] for i in range(6)]
    for p in parcels:
        p[2] = float(np.array(p[:2]) @ r)
    centroid = np.mean(parcels, axis=0)
    footprint = schemas.Footprint(
        aim="first",
        first_m=parcels[0],
        last_m=parcels[-1],
        centroid_m=list(centroid),
        spread_m=0.7,
        length_m=2.0,
        parcels_m=parcels,
    )
    return release, footprint


def _verification(samples, r, peak, failure) -> schemas.Verification:
    """A re-flight's figures: a small miss, the samples' least clearance above the terrain."""
    positions = np.array([s.position_m for s in samples])
    clearance = positions[:, 2] - positions[:, :2] @ r
    k = int(np.argmin(clearance))
    return schemas.Verification(
        integrator="made-up",
        impact_m=[0.05, -0.02, 0.0],
        miss_distance_m=0.054,
        centroid_miss_m=0.054,
        min_clearance_m=float(clearance[k]),
        min_clearance_position_m=list(positions[k]),
        min_clearance_time_s=float(samples[k].t_s),
        peak_speed_mps=peak,
        max_state_error_m=0.01,
        survives_release_failure=not failure.hits_terrain,
        release_failure=failure,
    )


def make_plan(
    heading_deg: float = 30.0,
    grade_percent: float = 20.0,
    uphill_bearing_deg: float = 120.0,
    release_model: str = "immediate",
    fall_time_s: float = 1.2,
    release_velocity_t: tuple[float, float] = (12.0, -3.0),
    stuck_hits_terrain: bool = True,
    plan_id: str = "p-test-1",
) -> schemas.Plan:
    """A plausible plan in the plane T of ``heading_deg`` over the given terrain."""
    x_t, r, rise = _plane(heading_deg, grade_percent, uphill_bearing_deg)

    def enu(x, z):
        return [float(x * x_t[0]), float(x * x_t[1]), float(z)]

    vx, vz = release_velocity_t
    t_app, t_rec, dt = 3.5, 3.0, 0.05
    entry_x, entry_z = -40.0, 25.0
    stages, (x_rel, z_rel), t_rel_len, t0 = _stages(
        release_model, fall_time_s, release_velocity_t, rise, t_app, t_rec, dt, (entry_x, entry_z)
    )
    vehicle = schemas.Vehicle()
    payload_kg = 0.85
    t_rel, t_end = t_app, t_app + t_rel_len
    samples = _samples(stages, enu, vehicle, payload_kg, t_rel, t_end)
    rel_p = np.array(enu(x_rel, z_rel))
    rel_v = np.array(enu(vx, vz))
    failure = _stuck_path(rel_p, rel_v, r, t_rel, stuck_hits_terrain, enu, (x_rel, z_rel), vx)

    release, footprint = _release_and_footprint(release_model, payload_kg, t_rel_len, x_t, r)

    request = schemas.PlanRequest(
        payload=schemas.Payload(mass_kg=payload_kg, release=release),
        environment=schemas.Environment(
            terrain=schemas.Terrain(
                grade_percent=grade_percent, uphill_bearing_deg=uphill_bearing_deg
            )
        ),
        constraints=schemas.Constraints(heading_deg=heading_deg),
    )
    env = envelope(vehicle, payload_kg)
    peak = float(max(np.hypot(s.velocity_mps[0], s.velocity_mps[1]) for s in samples))
    return schemas.Plan(
        abort_gate=_abort_gate(samples, r, 0.6 * t_app),
        id=plan_id,
        status="optimal",
        request=request,
        heading_deg=heading_deg,
        cost=schemas.CostTerms(total=1.0, time=6.5, release_altitude=z_rel, release_speed=vx),
        entry=schemas.Entry(position_m=enu(entry_x, entry_z), velocity_mps=[0, 0, 0], pitch_rad=0),
        release=schemas.ReleaseEvent(
            time_s=t_rel,
            position_m=list(rel_p),
            velocity_mps=list(rel_v),
            height_above_terrain_m=float(rel_p[2] - r @ rel_p[:2]),
            horizontal_distance_m=float(abs(x_rel)),
            fall_time_s=fall_time_s,
            end_time_s=t_end,
        ),
        stages=[
            schemas.StageTimes(name="approach", start_s=0.0, end_s=t_app, intervals=40),
            schemas.StageTimes(name="release", start_s=t_app, end_s=t_end, intervals=10),
            schemas.StageTimes(name="recovery", start_s=t_end, end_s=t0 + t_rec, intervals=40),
        ],
        dt_s=dt,
        trajectory=samples,
        envelope=env,
        peak_horizontal_speed_mps=peak,
        speed_gain=peak / env.loaded.v_nd_mps,
        footprint=footprint,
        verification=_verification(samples, r, peak, failure),
        solver=schemas.SolverFigures(
            iterations=42, wall_ms=123.0, solves=3, return_status="Solve_Succeeded"
        ),
    )
