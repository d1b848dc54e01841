"""Every plan re-flown before anyone flies it.

The planned controls (held over each interval, as planned) are flown again by
an independent, adaptive, high-order integrator (scipy's DOP853, tight
tolerances) with the release model integrated as the ODE it is: the mass
step of eq. 8, the constant flow of eq. 9, and eq. 11 in the mass itself
(not the sqrt substitution of the compiled problem). From that flight come
the payload's impact on the terrain plane and its miss distance, the
minimum clearance and the peak speed.

Then the release-failure check: the same controls with the payload stuck
(full mass to the end), followed by the best a tracker could do (level
attitude, full thrust) until the fall is stopped. The paper's 7th test
crashed in exactly this case.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from planner.ballistics import landing_along_plane
from planner.dynamics import accelerations, state_derivative
from planner.manoeuvre import Manoeuvre
from planner.scenario import BucketRelease, PumpRelease

RTOL = 1e-10
ATOL = 1e-9
INTEGRATOR = f"scipy DOP853 rtol={RTOL:g} atol={ATOL:g}, controls held per interval"
FAILURE_HORIZON_S = 15.0
"""How long the stuck-payload flight may go on after the plan ends."""
PATH_STEP_S = 0.05


@dataclass
class Flight:
    """A re-flown trajectory: dense samples and where it ended."""

    times: np.ndarray
    states: np.ndarray  # (n, 5)
    payload: np.ndarray  # (n,) payload mass still on board
    hit_terrain: bool = False
    parcels: list[tuple[float, float]] = field(default_factory=list)  # (mass, landing p_x)
    first_px: float = float("nan")  # landing of the parcel released at t_rel


@dataclass(frozen=True)
class Verification:
    impact_px: float
    miss_distance_m: float
    centroid_px: float
    centroid_miss_m: float
    min_clearance_m: float
    min_clearance_px_pz: tuple[float, float]
    min_clearance_time_s: float
    peak_speed_mps: float
    peak_horizontal_speed_mps: float
    max_state_error_m: float
    failure_hits_terrain: bool
    failure_impact_px_pz: tuple[float, float] | None
    failure_impact_time_s: float | None
    failure_impact_speed_mps: float | None
    failure_min_clearance_m: float
    failure_path: np.ndarray  # (n, 2): p_x, p_z


def verify(plan: Manoeuvre) -> Verification:
    """Re-fly ``plan`` and report the figures of :class:`Verification`."""
    flight = fly(plan, payload_stuck=False)
    stuck = fly(plan, payload_stuck=True)
    rise = plan.plane.rise
    clearance = flight.states[:, 2] - flight.states[:, 0] * rise
    i_min = int(np.argmin(clearance))
    speed = np.hypot(flight.states[:, 1], flight.states[:, 3])

    # Plan against re-flight at the nodes.
    errors = []
    for t, x in zip(plan.node_times, plan.states, strict=True):
        j = int(np.argmin(np.abs(flight.times - t)))
        errors.append(math.hypot(flight.states[j, 0] - x[0], flight.states[j, 2] - x[2]))

    total = sum(m for m, _ in flight.parcels)
    centroid = sum(m * x for m, x in flight.parcels) / total if total > 0 else float("nan")
    first = flight.first_px
    aim = plan.scenario.payload.release.aim
    aimed = centroid if aim == "centroid" else first

    def miss(px: float) -> float:
        return abs(px) * math.sqrt(1.0 + rise * rise)  # along the terrain plane

    s_clear = stuck.states[:, 2] - stuck.states[:, 0] * rise
    failure_impact = failure_time = failure_speed = None
    if stuck.hit_terrain:
        last = stuck.states[-1]
        failure_impact = (float(last[0]), float(last[2]))
        failure_time = float(stuck.times[-1])
        failure_speed = float(math.hypot(last[1], last[3]))
    path_times = np.arange(0.0, stuck.times[-1], PATH_STEP_S)
    path = np.column_stack([np.interp(path_times, stuck.times, stuck.states[:, 0]),
                            np.interp(path_times, stuck.times, stuck.states[:, 2])])
    path = np.vstack([path, stuck.states[-1, [0, 2]]])
    return Verification(
        impact_px=float(aimed),
        miss_distance_m=miss(aimed),
        centroid_px=float(centroid),
        centroid_miss_m=miss(centroid),
        min_clearance_m=float(clearance[i_min]),
        min_clearance_px_pz=(float(flight.states[i_min, 0]), float(flight.states[i_min, 2])),
        min_clearance_time_s=float(flight.times[i_min]),
        peak_speed_mps=float(speed.max()),
        peak_horizontal_speed_mps=float(np.abs(flight.states[:, 1]).max()),
        max_state_error_m=float(max(errors)),
        failure_hits_terrain=stuck.hit_terrain,
        failure_impact_px_pz=failure_impact,
        failure_impact_time_s=failure_time,
        failure_impact_speed_mps=failure_speed,
        failure_min_clearance_m=float(s_clear.min()),
        failure_path=path,
    )


def fly(plan: Manoeuvre, payload_stuck: bool) -> Flight:
    """Fly the planned controls from the planned start with the real release model."""
    scenario = plan.scenario
    vehicle = scenario.vehicle
    release = scenario.payload.release
    m_uav, m_p = vehicle.mass_kg, scenario.payload.mass_kg
    k, k_theta = vehicle.drag_k_kg_per_m, vehicle.pitch_gain_per_s
    wa, wv, rise = plan.plane.wind_along, plan.plane.wind_vertical, plan.plane.rise
    t_rel = plan.release_time

    def rhs_for(theta_ref: float, thrust: float, releasing: bool):
        def rhs(_t, z):
            payload = max(z[5], 0.0)
            mass = m_uav + payload
            dx = state_derivative(z[:5], theta_ref, thrust, mass, k, k_theta, wa, wv)
            dm = 0.0
            if releasing and payload > 0.0:
                if isinstance(release, PumpRelease):
                    dm = -release.flow_kg_per_s
                elif isinstance(release, BucketRelease):
                    _, az = accelerations(z[:5], thrust, mass, k, wa, wv)
                    g_f = max(az + 9.80665, 0.0)  # g + dv_z/dt, eq. 11
                    dm = -release.hole_area_m2 * math.sqrt(
                        2.0 * g_f * release.fluid_density_kg_per_m3 * payload
                        / release.base_area_m2)
            return [*dx, dm]
        return rhs

    def ground(_t, z):
        return z[2] - z[0] * rise

    ground.terminal = True
    ground.direction = -1

    z = [*plan.states[0], m_p]
    times, states, payload = [0.0], [list(plan.states[0])], [m_p]
    flight = Flight(np.array([]), np.array([]), np.array([]))
    parcels: list[tuple[float, float]] = []
    first_px = float("nan")

    def record(sol, t0, t1):
        ts = np.linspace(t0, t1, 9)[1:]
        ys = sol.sol(ts) if sol.sol is not None else sol.y[:, -1:]
        for t, y in zip(ts, ys.T, strict=False):
            times.append(float(t))
            states.append(list(y[:5]))
            payload.append(float(y[5]))

    def leg(theta_ref, thrust, releasing, t0, t1):
        nonlocal z
        sol = solve_ivp(rhs_for(theta_ref, thrust, releasing), (t0, t1), z, method="DOP853",
                        rtol=RTOL, atol=ATOL, dense_output=True, events=ground)
        end = float(sol.t[-1])
        record(sol, t0, end)
        z = list(sol.y[:, -1])
        if releasing and not payload_stuck and release.model != "immediate":
            _collect_parcels(sol, t0, end, rise, parcels)
        return sol.status == 1  # stopped by the ground event

    hit = False
    for kk in range(plan.shape.intervals):
        t0, t1 = float(plan.node_times[kk]), float(plan.node_times[kk + 1])
        if not payload_stuck and kk == plan.release_node:
            first_px = float(landing_along_plane(z[0], z[1], z[2], z[3], rise))
            if release.model == "immediate":
                parcels.append((m_p, first_px))
                z[5] = 0.0  # eq. 8: the whole payload leaves at t_rel
        theta_ref, u = plan.controls[kk]
        # Outflow goes on past the planned release stage while fluid is left.
        releasing = (not payload_stuck) and t0 >= t_rel - 1e-12
        if leg(float(theta_ref), float(u) * plan.thrust_limit, releasing, t0, t1):
            hit = True
            break
    if payload_stuck and not hit:
        # The tracker's best effort: level attitude, full thrust, until the fall stops.
        t0 = plan.final_time
        t_end = t0 + FAILURE_HORIZON_S
        while t0 < t_end and not hit:
            t1 = min(t0 + 0.25, t_end)
            hit = leg(0.0, plan.thrust_limit, False, t0, t1)
            t0 = t1
            if z[3] >= 0.0 and z[2] - z[0] * rise > 0.0:
                break
    flight.times = np.array(times)
    flight.states = np.array(states)
    flight.payload = np.array(payload)
    flight.hit_terrain = hit
    flight.parcels = parcels
    flight.first_px = first_px
    return flight


def _collect_parcels(sol, t0: float, t1: float, rise: float,
                     parcels: list[tuple[float, float]]) -> None:
    """Landing points of the fluid that left between t0 and t1 (ideal ballistics)."""
    ts = np.linspace(t0, t1, 17)
    ys = sol.sol(ts)
    for a in range(len(ts) - 1):
        mass = ys[5, a] - ys[5, a + 1]
        if mass <= 0.0:
            continue
        mid = 0.5 * (ys[:, a] + ys[:, a + 1])
        parcels.append((float(mass),
                        float(landing_along_plane(mid[0], mid[1], mid[2], mid[3], rise))))
