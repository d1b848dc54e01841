"""Every plan re-flown before anyone flies it, in the truth model.

The planned controls (held over each interval, as planned) are flown again by
an independent fine-step integrator, in the truth model of
:mod:`planner.model.airframe` (eq. 2's drag, the motors' lag, the attitude authority and
the pitch-rate limit; the request's ``truth_model`` switches each), with the release
model integrated as the ODE it is (its :meth:`~planner.model.release.ReleaseModel.flight_rate` and
:meth:`~planner.model.release.ReleaseModel.flight_drops`): the mass step of
eq. 8, the constant flow of eq. 9, and eq. 11 in the mass itself (not the sqrt
substitution of the compiled problem). From that
flight come the payload's impact on the terrain plane and its miss distance,
the minimum clearance and the peak speed, and each obstacle's least clearance
(:mod:`planner.report.obstacles`).

Then the release-failure check: the same controls with the payload stuck
(full mass to the end), followed by the best a tracker could do (level
attitude, full thrust) until the fall is stopped. The paper's 7th test
crashed in exactly this case. A plan with the stuck-payload branch
(``safety.failsafe = "stuck_payload"``) is checked on that branch instead:
its approach, then from t_rel the branch's own controls, the whole payload
aboard, then level at full thrust.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from planner.airspace.wind_profile import profile_values
from planner.compiled.flights import SAMPLES_PER_INTERVAL, Flights, flight_inputs
from planner.model.airframe import FlownVehicle, TruthModel
from planner.model.constants import GRAVITY_MPS2
from planner.model.environment import terrain_gradient, wind_velocity
from planner.model.scenario import Scenario
from planner.report.manoeuvre import Manoeuvre
from planner.report.obstacles import obstacle_clearances

FAILURE_STEP_S = 0.5
FAILURE_STEPS = 30
"""After the plan, the vehicle flies level at full thrust for up to 15 s."""
PATH_STEP_S = 0.05


@dataclass
class Flight:
    """A re-flown trajectory at the samples: times, states (n, 5), payload aboard (n,)."""

    times: np.ndarray
    states: np.ndarray
    payload: np.ndarray


@dataclass(frozen=True)
class Verification:
    integrator: str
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
    obstacles: tuple[dict[str, Any], ...] = ()
    """Each of the request's obstacles against the re-flight (``schemas.ObstacleClearance``,
    :mod:`planner.report.obstacles`), in the request's order; empty without them."""


def fly(
    plan: Manoeuvre, flights: Flights, payload_stuck: bool, model: TruthModel | None = None
) -> Flight:
    """Fly the planned controls from the planned start with the real release model, in the
    truth model ``model`` (default: the scenario's, ``truth_model`` of the request).

    Each interval commands the plan's total thrust at its start node (eq. 7) and its pitch
    reference; after the plan the vehicle levels off (:func:`levelling_thrust_n`) for
    :data:`FAILURE_STEPS` steps of :data:`FAILURE_STEP_S` (:func:`safe_from` says from
    when it no longer needed to).
    """
    scenario = plan.scenario
    vehicle, payload = scenario.vehicle, scenario.payload
    release = payload.release
    flown = FlownVehicle.of(model or scenario.truth_model, vehicle)
    n = plan.intervals
    steps = np.diff(plan.node_times)
    inputs = flight_inputs(type(release), plan.shape.wind_profile)
    q = np.zeros((len(inputs), n + FAILURE_STEPS))
    row = {name: i for i, name in enumerate(inputs)}
    q[row["theta_ref"], :n] = plan.controls[:, 0]
    q[row["thrust"], :n] = plan.interval_thrust()[1]
    q[row["dt"], :n] = steps
    if not payload_stuck:
        # The release starts at t_rel and outflow goes on while fluid is left.
        q[row["releasing"], plan.release_node :] = 1.0
        for offset, share in release.flight_drops(plan.shape.release):
            q[row["drop"], plan.release_node + offset] = share
    # The tracker's best effort after the plan: level attitude, full thrust.
    q[row["theta_ref"], n:] = 0.0
    q[row["thrust"], n:] = levelling_thrust_n(scenario)
    q[row["dt"], n:] = FAILURE_STEP_S
    q[row["m_uav"]] = vehicle.mass_kg
    q[row["k_drag"]] = vehicle.drag_k_kg_per_m
    q[row["k_theta"]] = vehicle.pitch_gain_per_s
    q[row["wind_along"]] = plan.plane.wind_along
    q[row["wind_vertical"]] = plan.plane.wind_vertical
    q[row["wind_across"]] = plan.plane.wind_across
    for name, value in asdict(flown).items():
        q[row[name]] = value
    for name, value in release.parameter_values().items():
        q[row[name]] = value
    if plan.profiled:
        _profile_inputs(plan, q, row)

    chain = flights.chain(release.model, q.shape[1], plan.shape.wind_profile)
    z0 = np.array([*plan.states[0], payload.mass_kg, q[row["thrust"], 0]])
    _, grid = chain(z0, q)
    fractions = np.linspace(0.0, 1.0, SAMPLES_PER_INTERVAL + 1)[1:]
    starts = np.concatenate([[0.0], np.cumsum(q[row["dt"]])[:-1]])
    times = (starts[:, None] + q[row["dt"]][:, None] * fractions[None, :]).ravel()
    return Flight(
        times=np.concatenate([[0.0], times]),
        states=np.vstack([plan.states[0], grid[:5].T]),
        payload=np.concatenate([[payload.mass_kg], grid[5]]),
    )


def _profile_inputs(plan: Manoeuvre, q: np.ndarray, row: dict[str, int]) -> None:
    """The wind profile's inputs of the re-flight (``flights.PROFILE_INPUTS``): x_T, r, a
    law's reference wind, the profile's numbers, and each interval's ground as a line
    through the ground under its planned start and end p_x (the plane's exactly; the tail
    after the plan on the last interval's line)."""
    scenario = plan.scenario
    wind = scenario.environment.wind
    q[row["heading_e"]], q[row["heading_n"]] = plan.heading_xy
    q[row["grad_e"]], q[row["grad_n"]] = terrain_gradient(scenario.environment.terrain)
    q[row["reference_e"]], q[row["reference_n"]] = wind_velocity(wind)
    for i, value in enumerate(profile_values(wind.profile)):
        q[row[f"profile_{i}"]] = value
    px = plan.states[:, 0]
    h = plan.ground.height_m(px)
    n = plan.intervals
    gap = np.diff(px)
    slope = np.where(np.abs(gap) > 1e-9, np.diff(h) / np.where(gap == 0.0, 1.0, gap), 0.0)
    q[row["ground_slope"], :n] = slope
    q[row["ground_0"], :n] = h[:-1] - slope * px[:-1]
    q[row["ground_slope"], n:] = slope[-1]
    q[row["ground_0"], n:] = h[-2] - slope[-1] * px[-2]


def _until(flight: Flight, samples: int) -> Flight:
    """The first ``samples`` samples of ``flight`` (the plan's part, without the tail)."""
    return Flight(flight.times[:samples], flight.states[:samples], flight.payload[:samples])


def levelling_thrust_n(scenario: Scenario) -> float:
    """The total thrust a vehicle levels off with after the plan: the vehicle's whole usable
    thrust f_th bar of the request, not a risk-bounded plan's reduced limit (its reserve is
    kept for exactly this), the same rule in the re-flight and in the Monte Carlo."""
    return scenario.vehicle.usable_thrust_n


def safe_from(flight: Flight, plan: Manoeuvre) -> int:
    """The sample after t_f from which ``flight`` is safe (the Monte Carlo's rule,
    :mod:`planner.risk.recovery`): climbing, its clearance not shrinking, above the
    terrain, and at a pitch at which the levelling thrust holds its weight; the last
    sample if it never is."""
    x, ground = flight.states, plan.ground
    mass = plan.scenario.vehicle.mass_kg + flight.payload
    held = levelling_thrust_n(plan.scenario) * np.cos(x[:, 4]) >= mass * GRAVITY_MPS2
    climbing = (x[:, 3] >= 0.0) & (x[:, 3] - x[:, 1] * ground.slope(x[:, 0]) >= 0.0) & held
    above = x[:, 2] - ground.height_m(x[:, 0]) > 0.0
    after = flight.times >= plan.final_time - 1e-9
    found = np.nonzero(after & climbing & above)[0]
    return int(found[0]) if found.size else len(flight.times) - 1


def verify(plan: Manoeuvre, flights: Flights, model: TruthModel | None = None) -> Verification:
    """Re-fly ``plan`` in the truth model ``model`` (default: the scenario's) and report the
    figures of :class:`Verification`; the clearance includes the pull-out after t_f until
    the vehicle is safe (:func:`safe_from`). Over a DEM the clearance is against the raw
    raster at every 1 ms sample (bilinear, :meth:`planner.terrain.site.DemLine.exact_m`) and
    the parcels land where their arcs meet it."""
    ground = plan.ground
    whole = fly(plan, flights, payload_stuck=False, model=model)
    end = safe_from(whole, plan) + 1
    clearance = whole.states[:end, 2] - ground.exact_m(whole.states[:end, 0])
    i_min = int(np.argmin(clearance))
    flight = _until(whole, SAMPLES_PER_INTERVAL * plan.intervals + 1)
    speed = np.hypot(flight.states[:, 1], flight.states[:, 3])

    # Plan against re-flight at the nodes (every SAMPLES_PER_INTERVAL-th sample).
    at_nodes = flight.states[::SAMPLES_PER_INTERVAL]
    gaps = np.hypot(at_nodes[:, 0] - plan.states[:, 0], at_nodes[:, 2] - plan.states[:, 2])

    # Landing of the parcel released at t_rel, and of the fluid as it leaves.
    k0 = plan.release_node * SAMPLES_PER_INTERVAL
    px, vx, pz, vz, _ = flight.states[k0]
    first = float(ground.landing_px(px, vx, pz, vz))
    if plan.shape.release == 0:
        centroid = first
    else:
        lost = -np.diff(whole.payload)
        mid = 0.5 * (whole.states[1:] + whole.states[:-1])
        m = mid[lost > 0]
        lands = ground.landing_px(m[:, 0], m[:, 1], m[:, 2], m[:, 3])
        centroid = float(np.dot(lost[lost > 0], lands) / lost[lost > 0].sum())
    aimed = centroid if plan.scenario.payload.release.aim == "centroid" else first

    # A failsafe plan's stuck payload flies the branch planned for it.
    failure = _release_failure(plan.failsafe or plan, flights, model)
    airspace = plan.scenario.airspace
    obstacles = (
        ()
        if airspace is None
        else tuple(
            obstacle_clearances(airspace, plan.heading_xy, whole.times[:end], whole.states[:end])
        )
    )
    return Verification(
        integrator=flights.description,
        impact_px=aimed,
        miss_distance_m=ground.distance_m(aimed),
        centroid_px=centroid,
        centroid_miss_m=ground.distance_m(centroid),
        min_clearance_m=float(clearance[i_min]),
        min_clearance_px_pz=(float(whole.states[i_min, 0]), float(whole.states[i_min, 2])),
        min_clearance_time_s=float(whole.times[i_min]),
        peak_speed_mps=float(speed.max()),
        peak_horizontal_speed_mps=float(np.abs(flight.states[:, 1]).max()),
        max_state_error_m=float(gaps.max()),
        obstacles=obstacles,
        **failure,
    )


def _release_failure(
    stuck_plan: Manoeuvre, flights: Flights, model: TruthModel | None
) -> dict[str, Any]:
    """The ``failure_*`` figures of :class:`Verification`: ``stuck_plan``'s controls flown
    with the payload aboard to the end, then level at full thrust until the fall stops
    (climbing above the terrain after the plan) or the vehicle hits the terrain."""
    stuck = fly(stuck_plan, flights, payload_stuck=True, model=model)
    s_clear = stuck.states[:, 2] - stuck_plan.ground.exact_m(stuck.states[:, 0])
    end = safe_from(stuck, stuck_plan) + 1
    below = np.nonzero(s_clear[:end] < 0.0)[0]
    impact = impact_time = impact_speed = None
    if below.size:
        i = int(below[0])
        a = s_clear[i - 1] / (s_clear[i - 1] - s_clear[i])  # where the clearance crosses zero
        point = stuck.states[i - 1] + a * (stuck.states[i] - stuck.states[i - 1])
        impact = (float(point[0]), float(point[2]))
        impact_time = float(stuck.times[i - 1] + a * (stuck.times[i] - stuck.times[i - 1]))
        impact_speed = float(math.hypot(point[1], point[3]))
        path_end = impact_time
    else:
        path_end = float(stuck.times[end - 1])
    path_times = np.append(np.arange(0.0, path_end, PATH_STEP_S), path_end)
    path = np.column_stack(
        [
            np.interp(path_times, stuck.times, stuck.states[:, 0]),
            np.interp(path_times, stuck.times, stuck.states[:, 2]),
        ]
    )
    if impact is not None:
        path[-1] = impact
    return {
        "failure_hits_terrain": impact is not None,
        "failure_impact_px_pz": impact,
        "failure_impact_time_s": impact_time,
        "failure_impact_speed_mps": impact_speed,
        "failure_min_clearance_m": float(s_clear[:end].min())
        if impact is None
        else float(s_clear[: below[0] + 1].min()),
        "failure_path": path,
    }
