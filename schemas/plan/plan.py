"""The plan: the optimised manoeuvre, its verification and the solver's figures."""

import math
from collections.abc import Sequence
from datetime import datetime

from pydantic import Field

from schemas.core.base import Output, Vec3
from schemas.core.enums import OMITTED_PARTS, ObstacleKind, OmittedPart, PlanStatus, ReleaseAim
from schemas.plan.decision import AbortGate, Verdict
from schemas.plan.envelope import EnvelopeResponse
from schemas.plan.exposure import ConventionalPlan, Exposure
from schemas.plan.flight_stacks import FlightStackLimits
from schemas.plan.risk_figures import Risk
from schemas.plan.trajectory import StageName, TrajectorySample
from schemas.request.plan_request import PlanRequest
from schemas.request.site import GeodeticStart


class Entry(Output):
    """The start of the manoeuvre: where the vehicle must be, and how fast."""

    position_m: Vec3 = Field(description="Entry point, ENU metres from the target on the ground")
    velocity_mps: Vec3 = Field(description="Entry ENU velocity over the ground, m/s")
    pitch_rad: float = Field(
        description="Entry pitch theta (eq. 6), rad; positive tilts thrust forward"
    )


def release_speed_mps(velocity_mps: Sequence[float]) -> float:
    """The release speed: the speed over the ground at the release, |v| of the ENU velocity
    (m/s), its horizontal and vertical parts together. The one definition every summary uses
    (the conventional drop's ``release.speed_mps`` too)."""
    return math.hypot(*velocity_mps)


class ReleaseEvent(Output):
    """When and where the release mechanism fires (the first parcel for gradual release)."""

    time_s: float = Field(description="t_rel: seconds from the start of the manoeuvre")
    position_m: Vec3 = Field(description="Release point, ENU metres from the target on the ground")
    velocity_mps: Vec3 = Field(description="ENU velocity over the ground at release, m/s")
    height_above_terrain_m: float = Field(
        description="Height of the release point above the terrain below it, m"
    )
    horizontal_distance_m: float = Field(description="From the release point to the target")
    fall_time_s: float = Field(description="t_ff of the aimed parcel")
    end_time_s: float = Field(description="When the payload is gone (= time_s if immediate)")

    @property
    def speed_mps(self) -> float:
        """The release speed, |v| over the ground (:func:`release_speed_mps`)."""
        return release_speed_mps(self.velocity_mps)

    @property
    def horizontal_speed_mps(self) -> float:
        """The horizontal part of the release speed, m/s."""
        return math.hypot(self.velocity_mps[0], self.velocity_mps[1])


class StageTimes(Output):
    name: StageName = Field(description="The stage: approach, release, recovery (or failsafe)")
    start_s: float = Field(description="Stage start, seconds from the start of the manoeuvre")
    end_s: float = Field(description="Stage end, seconds from the start of the manoeuvre")
    intervals: int = Field(description="Shooting intervals of this stage (request.nodes)")


class Footprint(Output):
    """Where the released payload lands on the terrain (planned, ideal ballistics)."""

    aim: ReleaseAim = Field(
        description="Which landing point the plan aims at the target: first parcel or centroid"
    )
    first_m: Vec3 = Field(
        description="Landing of the first parcel, ENU metres from the target on the ground"
    )
    last_m: Vec3 = Field(
        description="Landing of the last parcel, ENU metres from the target on the ground"
    )
    centroid_m: Vec3 = Field(
        description="Landings' mass centroid, ENU metres from the target on the ground"
    )
    spread_m: float = Field(description="Mass-weighted RMS distance of parcels from the centroid")
    length_m: float = Field(description="Distance from the first to the last parcel")
    parcels_m: list[Vec3] = Field(description="Landing points of the released parcels, in order")


class PlaneStrike(Output):
    """A stretch along the heading where a plan on the plane would be in the DEM's ground."""

    from_m: float = Field(description="Where it starts: p_x along the heading, target at 0")
    to_m: float = Field(description="Where it ends: p_x along the heading, target at 0")
    worst_m: float = Field(description="p_x of its deepest point")
    depth_m: float = Field(description="How far the ground rises above plane + h_min there")


class SiteReport(Output):
    """The DEM a plan flew over (``environment.terrain.dem_id``) and the plane against it."""

    dem_id: str = Field(description="The DEM the plan's ground is")
    vertical_datum: str = Field(
        description="The DEM's heights' datum: ellipsoid, egm96 or egm2008; every height in "
        "the plan stays relative to the target's ground"
    )
    target_ground_m: float = Field(description="The target's ground in that datum (bilinear)")
    ground_samples: int = Field(
        description="Coefficients of the solver's ground profile along the heading (eq. 18)"
    )
    plane_would_hit: bool = Field(
        description="Whether a plan keeping min_clearance_m above the request's terrain plane "
        "along this heading would meet the DEM"
    )
    plane_check: str = Field(description="That check in words")
    plane_strikes: list[PlaneStrike] = Field(
        description="Where along the heading a plan on the plane would be in the ground"
    )


class StartConversion(Output):
    """A start the request gave in WGS84 (``start.position``) or as a bearing from the
    target, and the ENU fields the plan flew from it (the plan's request carries those)."""

    position: GeodeticStart | None = Field(description="The WGS84 start as given, if one was")
    bearing_from_target_deg: float | None = Field(
        description="The bearing of the start from the target as given, if one was"
    )
    distance_m: float = Field(description="The start's distance from the target, m (derived)")
    altitude_m: float = Field(
        description="The start's height above the target, m (derived from position.alt_m, "
        "else as requested)"
    )
    heading_deg: float = Field(description="The heading, from the start towards the target")
    notes: list[str] = Field(description="What the conversion had to assume, in words")


class ObstacleClearance(Output):
    """One obstacle or keep-out zone of ``environment.obstacles`` against the flown path."""

    name: str = Field(
        description="Its GeoJSON name, id, or 'feature N' (N counts from 0, as in "
        "environment.obstacles.features.N)"
    )
    kind: ObstacleKind = Field(description="obstacle (a prism), power_line (a wire) or no_fly")
    least_clearance_m: float = Field(
        description="Least distance from the path to it (no_fly: horizontal distance outside "
        "the polygon), checked at the verifier's 1 ms steps; negative = inside"
    )
    margin_m: float = Field(description="The distance the plan keeps from it (safety margin)")
    binds: bool = Field(
        description="Whether it shapes the plan: its clearance within 0.05 m of the margin"
    )
    at_time_s: float = Field(description="When the path is nearest to it, s from the start")
    at_m: Vec3 = Field(description="Where the path is then, ENU metres from the target")


class ReleaseFailure(Output):
    """The same controls flown with the payload stuck (full mass), then full thrust level."""

    hits_terrain: bool = Field(description="Whether the stuck-payload flight touches the terrain")
    impact_m: Vec3 | None = Field(
        description="Where it touches, ENU metres from the target on the ground; or null"
    )
    impact_time_s: float | None = Field(
        description="When it touches, seconds from the start; null if it does not"
    )
    impact_speed_mps: float | None = Field(
        description="Speed at the touch, m/s; null if it does not"
    )
    min_clearance_m: float = Field(
        description="Least height above the terrain of the stuck-payload flight, m"
    )
    path_m: list[Vec3] = Field(description="The stuck-payload path, sampled at 0.05 s")


class Verification(Output):
    """The plan re-flown by an independent fine-step integrator."""

    integrator: str = Field(description="The re-flight's integrator and step")
    impact_m: Vec3 = Field(description="Where the aimed payload hits the terrain")
    miss_distance_m: float = Field(description="From the aimed impact to the target")
    centroid_miss_m: float = Field(description="From the verified mass centroid to the target")
    min_clearance_m: float = Field(
        description="Least height above the terrain after the release, m (limit: min_clearance_m)"
    )
    min_clearance_position_m: Vec3 = Field(
        description="Where the least clearance is, ENU metres from the target on the ground"
    )
    min_clearance_time_s: float = Field(
        description="When the least clearance is, seconds from the start"
    )
    peak_speed_mps: float = Field(description="Highest speed over the ground of the re-flight, m/s")
    max_state_error_m: float = Field(description="Largest gap between plan and re-flight")
    survives_release_failure: bool = Field(
        description="Whether the flight with the payload stuck keeps off the terrain"
    )
    release_failure: ReleaseFailure = Field(
        description="The same controls flown with the payload stuck"
    )


class CostTerms(Output):
    """The terms of eq. 15: J = w_t t_f + w_pz p_z(t_rel) - w_vx v_x(t_rel)."""

    total: float = Field(description="J of eq. 15, the sum of the three terms")
    time: float = Field(description="w_t t_f: the duration term")
    release_altitude: float = Field(description="w_pz p_z(t_rel): the release-height term")
    release_speed: float = Field(
        description="-w_vx v_x(t_rel): the release-speed term (negative: a reward)"
    )


class SolverFigures(Output):
    iterations: int = Field(description="IPOPT iterations of the chosen solve")
    wall_ms: float = Field(description="Planner wall time, ms, heading search included")
    solves: int = Field(description="NLP solves, heading search included")
    return_status: str = Field(description="IPOPT's return status of the chosen solve")
    warm_started: bool = Field(
        False, description="Whether the solve started from a stored solution (re-plans)"
    )
    headings_tried_deg: list[float] = Field(
        default_factory=list, description="Headings the search solved for, compass degrees"
    )


class SolverState(Output):
    """The raw NLP solution (primal and dual), kept so a re-plan can warm-start from it.

    Opaque to clients: its layout is the planner's, for one problem shape.
    """

    release_model: str = Field(description="The release model of the solved problem")
    approach: int = Field(description="Approach intervals of the solved problem")
    release: int = Field(description="Release intervals of the solved problem")
    recovery: int = Field(description="Recovery intervals of the solved problem")
    heading_free: bool = Field(description="Whether the heading was a decision variable")
    failsafe: bool = Field(False, description="With the stuck-payload branch")
    keep_out: bool = Field(False, description="With the fire zone's keep-out rows")
    w: list[float] = Field(description="Primal solution vector (opaque)")
    lam_w: list[float] = Field(description="Bound multipliers (opaque)")
    lam_g: list[float] = Field(description="Constraint multipliers (opaque)")


class PlanTimings(Output):
    """Where the time of one plan went, as the planning service measured it."""

    queue_ms: float = Field(description="Waiting for a free solver worker")
    solve_ms: float = Field(description="In the worker: planner.plan or planner.replan")
    total_ms: float = Field(description="From acceptance of the request to the stored plan")


class SafetyRound(Output):
    """One round of constraint back-off (planner/safety/risk_bound.py)."""

    clearance_backoff_m: float = Field(description="Added to min_clearance_m for this plan")
    thrust_reserve: float = Field(description="Share of the usable thrust the plan left unused")
    cost: float = Field(description="J of eq. 15 of this round's plan")
    ground_contacts: int = Field(description="Closed-loop flights that touched the terrain")
    samples: int = Field(description="Closed-loop flights of this round")
    ground_contact_upper: float = Field(
        description="One-sided Wilson upper bound of the ground-contact share at `confidence`"
    )
    stuck_payload_survives: bool | None = Field(
        None,
        description="With safety.failsafe = stuck_payload as well: whether this round's "
        "stuck-payload branch, re-flown in the truth model, keeps off the terrain",
    )


class SafetyReport(Output):
    """How a risk-bounded plan met (or missed) its bound, round by round."""

    max_ground_contact_probability: float = Field(
        description="The requested bound p on the ground-contact probability"
    )
    confidence: float = Field(description="One-sided confidence of the Wilson upper bound")
    samples: int = Field(description="Closed-loop flights a round flies")
    met: bool = Field(description="Whether a round's upper bound was at most the bound")
    rounds: list[SafetyRound] = Field(description="Every back-off round, in order")
    reached: float | None = Field(description="The lowest upper bound of any round")


class Omission(Output):
    """Something the request asked for that the plan does not carry, and why: the deadline
    left no time for it (the plan's own solve comes first), or it failed."""

    part: OmittedPart = Field(
        description="; ".join(f"{part} ({what})" for part, what in OMITTED_PARTS.items())
    )
    reason: str = Field(description="Why, in words, and what to change to get it")


class Plan(Output):
    """One planned drop. ``id`` and ``created_at`` are set by the service."""

    id: str | None = Field(
        None, description="The plan's id (set by the service; null for a local plan)"
    )
    created_at: datetime | None = Field(
        None, description="When the service accepted the request (UTC)"
    )
    replanned_from: str | None = Field(
        None, description="Id of the plan this one re-planned, if any"
    )
    status: PlanStatus = Field(
        description="optimal, infeasible or solver_failed (then `reason` says why)"
    )
    reason: str | None = Field(None, description="Why it is not optimal, in words")
    verdict: Verdict | None = Field(
        None,
        description="Go or no-go under request.verdict's thresholds, with a reason per check "
        "(set where the plan is finished: every stored or written plan has one)",
    )
    request: PlanRequest = Field(description="The request as validated, every default filled in")
    heading_deg: float | None = Field(
        None, description="Heading of the approach, compass degrees clockwise from north"
    )
    cost: CostTerms | None = Field(None, description="The terms of the cost J (eq. 15)")
    entry: Entry | None = Field(None, description="Where the manoeuvre starts")
    release: ReleaseEvent | None = Field(None, description="When and where the payload is released")
    abort_gate: AbortGate | None = Field(
        None,
        description=(
            "The last point of the approach from which the drop can still be called off "
            "and flown around (the loaded pull-out keeps the clearance); null when not even "
            "the start can be, or when there is no plan"
        ),
    )
    stages: list[StageTimes] = Field(
        default_factory=list, description="The stages with their times"
    )
    dt_s: float = Field(0.02, description="Sample interval of trajectory, s")
    trajectory: list[TrajectorySample] = Field(
        default_factory=list, description="The planned flight sampled every dt_s"
    )
    failsafe_trajectory: list[TrajectorySample] | None = Field(
        None,
        description=(
            "With safety.failsafe = stuck_payload: the flight if the payload does not leave, "
            "at the same dt and with the same fields as trajectory: the approach, then from "
            "the release time the branch (stage failsafe, full mass) that keeps the "
            "clearance and ends climbing. Null otherwise"
        ),
    )
    envelope: EnvelopeResponse = Field(
        description="Envelope figures of the vehicle, loaded and unloaded (eqs. 3-5)"
    )
    peak_horizontal_speed_mps: float | None = Field(
        None, description="Highest horizontal speed over the ground, m/s"
    )
    speed_gain: float | None = Field(None, description="Peak horizontal speed / v_nd (loaded)")
    footprint: Footprint | None = Field(
        None, description="Where the payload lands (ideal ballistics)"
    )
    verification: Verification | None = Field(
        None, description="The plan re-flown by an independent integrator"
    )
    risk: Risk | None = Field(
        None, description="The Monte Carlo of the plan (request.risk; docs/risk.md)"
    )
    flight_stack_limits: FlightStackLimits | None = Field(
        None, description="PX4 and ArduPilot parameters the plan needs (docs/service.md)"
    )
    safety: SafetyReport | None = Field(
        None, description="With safety.max_ground_contact_probability: the rounds of back-off"
    )
    exposure: Exposure | None = Field(
        None, description="The trajectory against request.fire_zone (every optimal plan)"
    )
    site: SiteReport | None = Field(
        None, description="Over a DEM: its datum and the terrain plane checked against it"
    )
    start_conversion: StartConversion | None = Field(
        None,
        description="With a WGS84 start or a bearing from the target: what was given and the "
        "ENU start derived from it",
    )
    obstacles: list[ObstacleClearance] | None = Field(
        None,
        description="With environment.obstacles: each one's least clearance and whether it "
        "binds, in the request's order",
    )
    conventional: ConventionalPlan | None = Field(
        None, description="The conventional drop of the same scenario (request.conventional)"
    )
    exposure_ratio: float | None = Field(
        None,
        description=(
            "Conventional time in zone / this plan's time in zone: how much longer the "
            "conventional drop stays in the heat (the paper's claim, quantified)"
        ),
    )
    omitted: list[Omission] = Field(
        default_factory=list,
        description=(
            "What the request asked that the plan leaves out, with the reason: the risk "
            "Monte Carlo or the conventional drop when the deadline (deadline_s, spent on "
            "the plan's own solve first) left no time for them, or a Monte Carlo that "
            "failed. Empty when the plan carries everything asked"
        ),
    )
    solver: SolverFigures = Field(description="The solver's figures")
    timings: PlanTimings | None = Field(None, description="Set by the service")
    solution: SolverState | None = Field(None, description="For warm-started re-planning")


class PlanSummary(Output):
    """A plan without its trajectory, for listings."""

    id: str = Field(description="The plan's id")
    created_at: datetime = Field(description="When the service accepted the request (UTC)")
    status: PlanStatus = Field(description="optimal, infeasible or solver_failed")
    reason: str | None = Field(None, description="Why it is not optimal, in words")
    heading_deg: float | None = Field(None, description="Heading of the approach, compass degrees")
    miss_distance_m: float | None = Field(
        None, description="Verified distance from the aimed impact to the target, m"
    )
    release_model: str = Field(description="immediate, pump or bucket")
    wall_ms: float = Field(description="Planner wall time, ms")
    seq: int | None = Field(
        None,
        description="Store sequence: plans are numbered in the order they were stored, "
        "never reused; pass the largest seen as ?stored_after= to sync",
    )
