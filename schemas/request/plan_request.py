"""The plan request: vehicle, payload, environment, start, constraints, weights, nodes.

Every field but ``payload.mass_kg`` defaults to the paper's experiment
(see docs/design.md). Frames: ENU with the origin at the target on the ground;
bearings are compass degrees clockwise from north.
"""

from typing import Annotated, Any, Literal

from pydantic import ConfigDict, Field, ValidationInfo, field_validator, model_validator
from pydantic_core import PydanticCustomError

from schemas.core.base import Strict, Vec3
from schemas.core.enums import ReleaseAim
from schemas.request.fire_zone import ConventionalSettings, FireZone
from schemas.request.risk_settings import NO_RISK, RiskSettings, TruthModel, Uncertainty
from schemas.request.site import GeodeticStart, Obstacles, WindProfile, wind_profile_problem
from schemas.request.verdict import VerdictSettings

Bearing = Annotated[float, Field(ge=0.0, le=360.0, description="Compass bearing, degrees")]

DEFAULT_MIN_THRUST_FRACTION = 0.12
"""PX4's MPC_THR_MIN default (src/modules/mc_pos_control/
multicopter_position_control_limits_params.yaml): the least collective thrust, normalised
to the motors' maximum, below which "roll/pitch/yaw torque control authority" is lost."""
DEFAULT_MAX_PITCH_RATE_DEG_PER_S = 220.0
"""PX4's MC_PITCHRATE_MAX default (src/modules/mc_att_control/mc_att_control_params.c):
the attitude controller's pitch-rate limit in every mode but acro."""

DEFAULT_DRAG_MODEL: Literal["per_axis", "vector"] = "vector"
"""The planning model's drag (bench/README.md, "Planning with eq. 2": which flies best in
the truth model)."""

MAX_NODES_PER_STAGE = 200
"""Upper bound on nodes per stage: keeps any one solve short (see server limits)."""


class Vehicle(Strict):
    """The multicopter without payload."""

    mass_kg: float = Field(3.02, ge=0.05, le=500.0, description="m_UAV, without payload")
    max_thrust_n: float = Field(51.0, ge=0.5, le=50000.0, description="All motors at full power")
    usable_thrust_fraction: float = Field(
        0.8, ge=0.05, le=1.0, description="Share of max thrust the planner may use (paper: 0.8)"
    )
    drag_k_kg_per_m: float = Field(
        0.17, ge=1e-3, le=100.0, description="Lumped drag k = rho C_D A in eq. 2 and 13"
    )
    pitch_gain_per_s: float = Field(
        4.0, ge=0.1, le=100.0, description="K_theta of the pitch loop, eq. 6"
    )
    min_thrust_fraction: float = Field(
        DEFAULT_MIN_THRUST_FRACTION,
        ge=0.0,
        le=0.5,
        description=(
            "Least collective thrust as a share of max_thrust_n, at every node of every "
            "stage: below it the rotors lose their attitude torque. Default PX4's "
            "MPC_THR_MIN (0.12; PX4 allows 0.05-0.5); 0 turns the floor off. Must be below "
            "usable_thrust_fraction"
        ),
    )
    max_pitch_rate_deg_per_s: float = Field(
        DEFAULT_MAX_PITCH_RATE_DEG_PER_S,
        ge=1.0,
        le=1800.0,
        description=(
            "Largest pitch rate K_theta (theta_ref - theta) of eq. 6 the plan may ask, deg/s. "
            "Default PX4's MC_PITCHRATE_MAX (220 deg/s; PX4 allows 0-1800)"
        ),
    )

    drag_model: Literal["per_axis", "vector"] = Field(
        DEFAULT_DRAG_MODEL,
        description=(
            "The drag the plan is made with: per_axis, eq. 13's k (v_i - w_i)|v_i - w_i| on "
            "each axis (the paper's planning model), or vector, eq. 2's k |v - w| (v - w) "
            "(the paper's physics, as the truth model flies it)"
        ),
    )

    @field_validator("min_thrust_fraction")
    @classmethod
    def _floor_below_usable(cls, share: float, info: ValidationInfo) -> float:
        # The floor must leave the plan room to command thrust: it is a share of the same
        # max_thrust_n as usable_thrust_fraction.
        usable = info.data.get("usable_thrust_fraction")
        if usable is not None and share >= usable:
            raise PydanticCustomError(
                "less_than", "less than usable_thrust_fraction", {"lt": usable}
            )
        return share


def _model_required(schema: dict) -> None:
    """``model`` is the union's tag: the validator needs it, so the JSON schema says so."""
    schema["required"] = sorted({*schema.get("required", []), "model"})


class ImmediateRelease(Strict):
    """Eq. 8: the whole payload leaves at once (a ball, a balloon)."""

    model_config = ConfigDict(json_schema_extra=_model_required)

    model: Literal["immediate"] = Field("immediate", description="Release model: immediate (eq. 8)")


class PumpRelease(Strict):
    """Eq. 9: a constant-flow pump empties the tank."""

    model_config = ConfigDict(json_schema_extra=_model_required)

    model: Literal["pump"] = Field("pump", description="Release model: pump (eq. 9)")
    flow_kg_per_s: float = Field(2.0, ge=1e-3, le=1000.0, description="Constant outflow")
    aim: ReleaseAim = Field(
        "first", description="Aim the first parcel (paper) or the mass-weighted centroid"
    )


class BucketRelease(Strict):
    """Eq. 11: a hole in the bottom of a bucket, Torricelli outflow under felt gravity."""

    model_config = ConfigDict(json_schema_extra=_model_required)

    model: Literal["bucket"] = Field("bucket", description="Release model: bucket (eq. 11)")
    hole_area_m2: float = Field(1.3e-3, ge=1e-6, le=1.0, description="a_hole")
    base_area_m2: float = Field(0.01, ge=1e-4, le=10.0, description="a_bucket")
    fluid_density_kg_per_m3: float = Field(1000.0, ge=1.0, le=5000.0, description="rho_f")
    aim: ReleaseAim = Field(
        "first", description="Aim the first parcel (paper) or the mass-weighted centroid"
    )

    @model_validator(mode="after")
    def _hole_smaller_than_base(self) -> "BucketRelease":
        if self.hole_area_m2 >= self.base_area_m2:
            raise ValueError(
                f"hole_area_m2 ({self.hole_area_m2}) must be smaller than base_area_m2 "
                f"({self.base_area_m2}): a hole cannot be the whole bottom"
            )
        return self


Release = Annotated[ImmediateRelease | PumpRelease | BucketRelease, Field(discriminator="model")]


class Payload(Strict):
    """The extinguishing agent carried and dropped."""

    mass_kg: float = Field(ge=0.001, le=500.0, description="m_pyld")
    release: Release = Field(
        default_factory=ImmediateRelease,
        description="How the payload leaves: immediate, pump or bucket (the `model` field)",
    )


class UniformWind(Strict):
    """Uniform wind parallel to the terrain; bearing is where it blows FROM."""

    speed_mps: float = Field(
        0.0, ge=0.0, le=40.0, description="Wind speed, m/s, uniform and parallel to the terrain"
    )
    from_bearing_deg: Bearing = 0.0


class Wind(UniformWind):
    """The wind over the site: uniform, or changing with height above the ground (``profile``;
    speed_mps then holds at the profile's reference height)."""

    profile: WindProfile | None = Field(
        None,
        description="How the wind changes with height: power_law, log_law or measured layers "
        "(the `model` field); null: uniform",
    )

    @model_validator(mode="after")
    def _profile_fits(self) -> "Wind":
        speed_given = bool({"speed_mps", "from_bearing_deg"} & self.model_fields_set)
        problem = wind_profile_problem(self.profile, speed_given)
        if problem is not None:
            raise ValueError(problem)
        return self


DEM_ID_PATTERN = r"^[A-Za-z0-9_-]{1,64}$"
"""What a stored DEM's id looks like (``POST /v1/terrains`` gives out 32 hex digits)."""


class Terrain(Strict):
    """The ground: the plane through the target (grade, 100 % = 45 degrees, and uphill
    bearing; the default, level), or a DEM stored with ``POST /v1/terrains`` (``dem_id``),
    which replaces the plane.

    One section with an optional ``dem_id`` rather than a tagged union: every request
    written before DEMs (no tag) means the same, and a plan's request, which carries every
    field with its default, validates again as it is."""

    grade_percent: float = Field(
        0.0, ge=0.0, le=100.0, description="Slope of the terrain plane, percent (100 % = 45 deg)"
    )
    uphill_bearing_deg: Bearing = 0.0
    dem_id: str | None = Field(
        None,
        pattern=DEM_ID_PATTERN,
        description="The id POST /v1/terrains gave a stored DEM: the ground is that DEM, "
        "not the plane (grade_percent must then be 0); null: the plane",
        examples=["5b1e0c6f2d9a4c3e8f7a6b5c4d3e2f1a"],
    )

    @model_validator(mode="after")
    def _dem_or_plane(self) -> "Terrain":
        if self.dem_id is not None and self.grade_percent != 0.0:
            raise ValueError(
                "give dem_id or a graded plane, not both: a DEM replaces the plane "
                "(leave out grade_percent, or give 0)"
            )
        return self


class Environment(Strict):
    wind: Wind = Field(default_factory=Wind, description="The wind over the site")
    terrain: Terrain = Field(
        default_factory=Terrain,
        description="The ground: the plane through the target (default level), or a stored "
        "DEM (dem_id)",
    )
    obstacles: Obstacles | None = Field(
        None,
        description="Obstacles and keep-out zones as a GeoJSON FeatureCollection (WGS84; "
        "needs the request's target)",
    )


class Start(Strict):
    """Where the manoeuvre begins: d behind the target along the heading, h above it; or as
    a WGS84 point, or as the bearing at which it lies from the target (either fixes the
    heading: the vehicle flies from the start towards the target)."""

    distance_m: float = Field(40.0, ge=1.0, le=1000.0, description="d, horizontal")
    altitude_m: float = Field(25.0, ge=0.5, le=500.0, description="h, above the target")
    speed_mps: float = Field(0.0, ge=0.0, le=60.0, description="Ground speed along the heading")
    bearing_from_target_deg: Bearing | None = Field(
        None,
        description="Where the start lies seen from the target, distance_m away: fixes the "
        "heading to the opposite bearing",
    )
    position: GeodeticStart | None = Field(
        None,
        description="The start as a WGS84 point (needs the request's target): distance_m "
        "and the heading follow from it, altitude_m too when it gives alt_m",
    )

    @model_validator(mode="after")
    def _one_start_rule(self) -> "Start":
        if self.position is not None and self.bearing_from_target_deg is not None:
            raise ValueError("give position or bearing_from_target_deg, not both")
        if self.position is not None and "distance_m" in self.model_fields_set:
            raise ValueError("give position or distance_m, not both: the distance follows")
        if self.position is not None and self.position.alt_m is not None:
            if "altitude_m" in self.model_fields_set:
                raise ValueError("give position.alt_m or altitude_m, not both")
        return self


class HeadingSector(Strict):
    """Allowed headings, clockwise from ``min_deg`` to ``max_deg`` (may wrap through north)."""

    min_deg: Bearing
    max_deg: Bearing


class Constraints(Strict):
    min_clearance_m: float = Field(3.0, ge=0.0, le=200.0, description="h_min in eq. 18")
    heading_deg: Bearing | None = Field(None, description="Fix the heading (psi)")
    heading_sector_deg: HeadingSector | None = Field(None, description="Limit the heading")

    @model_validator(mode="after")
    def _one_heading_rule(self) -> "Constraints":
        if self.heading_deg is not None and self.heading_sector_deg is not None:
            raise ValueError("give heading_deg or heading_sector_deg, not both")
        return self


class Weights(Strict):
    """w_t, w_pz and w_vx of the cost, eq. 15."""

    time: float = Field(
        1.0,
        ge=0.0,
        le=1000.0,
        description="w_t of eq. 15: cost per second of the manoeuvre's duration t_f",
    )
    release_altitude: float = Field(
        1.0,
        ge=0.0,
        le=1000.0,
        description="w_pz of eq. 15: cost per metre of release height p_z(t_rel)",
    )
    release_speed: float = Field(
        1.0,
        ge=0.0,
        le=1000.0,
        description="w_vx of eq. 15: reward per m/s of speed along the heading at release",
    )


class Nodes(Strict):
    """Shooting intervals per stage: N_app, N_rel (gradual release only), N_rec."""

    approach: int = Field(
        40,
        ge=4,
        le=MAX_NODES_PER_STAGE,
        description="Shooting intervals of the approach stage (dive to the release)",
    )
    release: int = Field(
        10,
        ge=2,
        le=MAX_NODES_PER_STAGE,
        description="Shooting intervals of the release stage (pump and bucket only)",
    )
    recovery: int = Field(
        40,
        ge=4,
        le=MAX_NODES_PER_STAGE,
        description="Shooting intervals of the recovery stage (pull-out and climb)",
    )


class Safety(Strict):
    """How the plan guards against what can go wrong; more guards may follow."""

    failsafe: Literal["none", "stuck_payload"] = Field(
        "none",
        description=(
            "stuck_payload: the plan must survive a release that fails. From the release "
            "state the vehicle, still carrying the whole payload, has a recovery of its own "
            "(the plan's failsafe_trajectory) that keeps the minimum clearance with the "
            "usable thrust and ends climbing. none: the paper's plan, whose release "
            "failure is only checked (verification.release_failure)"
        ),
    )
    max_ground_contact_probability: float | None = Field(
        None,
        gt=0.0,
        le=0.5,
        description=(
            "Bound on the probability that the vehicle touches the terrain, flown closed "
            "loop under the request's uncertainty (planner.risk). The planner backs off its "
            "clearance and keeps a thrust reserve, round by round, until the upper "
            "confidence bound of the Monte Carlo's share of ground contacts is at most this "
            "(the plan's safety report); none: no bound"
        ),
    )
    confidence: float = Field(
        0.95,
        ge=0.5,
        le=0.999,
        description=(
            "One-sided confidence of the bound: the Wilson upper bound at this level of the "
            "share of flights that touch the terrain must be at most "
            "max_ground_contact_probability"
        ),
    )


class GeodeticPoint(Strict):
    """The target on WGS84; enables geodetic output."""

    lat_deg: float = Field(
        ge=-90.0, le=90.0, description="WGS84 latitude of the target, degrees north"
    )
    lon_deg: float = Field(
        ge=-180.0, le=180.0, description="WGS84 longitude of the target, degrees east"
    )
    alt_m: float | None = Field(
        0.0,
        ge=-500.0,
        le=9000.0,
        description="Height of the target's ground, in alt_datum; null: from the site's DEM "
        "(left out over a DEM: null too)",
    )
    alt_datum: Literal["ellipsoid", "amsl"] = Field(
        "ellipsoid",
        description="What alt_m is measured from: the WGS84 ellipsoid, or mean sea level "
        "(the EGM96 geoid; exports convert with it when the server has its grid)",
    )


class PlanRequest(Strict):
    """Everything the planner needs for one drop."""

    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "payload": {"mass_kg": 0.85, "release": {"model": "immediate"}},
                    "environment": {
                        "wind": {"speed_mps": 3.0, "from_bearing_deg": 135.0},
                        "terrain": {"grade_percent": 0.0, "uphill_bearing_deg": 0.0},
                    },
                    "start": {"distance_m": 40.0, "altitude_m": 25.0},
                },
                {
                    "payload": {"mass_kg": 0.85, "release": {"model": "pump"}},
                    "safety": {"failsafe": "stuck_payload"},
                    "target": {"lat_deg": 50.0755, "lon_deg": 14.4378, "alt_m": 250.0},
                },
            ]
        }
    )

    vehicle: Vehicle = Field(
        default_factory=Vehicle,
        description="The multicopter without payload (default: the paper's)",
    )
    payload: Payload = Field(
        description="The payload and how it is released; mass_kg is the one required field"
    )
    environment: Environment = Field(
        default_factory=Environment, description="Wind and terrain at the site"
    )
    start: Start = Field(
        default_factory=Start, description="Where the manoeuvre begins, relative to the target"
    )
    constraints: Constraints = Field(
        default_factory=Constraints,
        description="Clearance above the terrain and the allowed headings",
    )
    weights: Weights = Field(default_factory=Weights, description="Weights of the cost J (eq. 15)")
    nodes: Nodes = Field(
        default_factory=Nodes, description="Discretisation of the three stages (eq. 12)"
    )
    safety: Safety = Field(
        default_factory=Safety, description="Stuck-payload failsafe and the ground-contact bound"
    )
    target: GeodeticPoint | None = Field(
        None, description="The target's geodetic position: adds WGS84 positions to exports"
    )
    name: str | None = Field(
        None,
        min_length=1,
        max_length=80,
        description="The operator's name for the plan, shown in plan lists (free text)",
    )
    uncertainty: Uncertainty = Field(
        default_factory=Uncertainty, description="What the plan's risk assessment samples"
    )
    risk: RiskSettings = Field(
        default_factory=RiskSettings, description="The plan's Monte Carlo (samples 0: off)"
    )
    truth_model: TruthModel = Field(
        default_factory=TruthModel,
        description="The vehicle the verification and the Monte Carlo fly: eq. 2's drag, "
        "the motors' lag, the attitude authority and the pitch-rate limit, each switchable",
    )
    verdict: VerdictSettings = Field(
        default_factory=VerdictSettings,
        description="The thresholds of the plan's go/no-go verdict (plan.verdict)",
    )
    fire_zone: FireZone = Field(
        default_factory=FireZone,
        description="The fire as a cylinder about the target: the plan's exposure, a keep-out",
    )
    conventional: ConventionalSettings = Field(
        default_factory=ConventionalSettings,
        description="The conventional drop inside the safe envelope (eqs. 3-5), for comparison",
    )

    @model_validator(mode="before")
    @classmethod
    def _dem_gives_the_target_height(cls, data: Any) -> Any:
        """Over a DEM a target without ``alt_m`` stands on the DEM's ground (``alt_m`` null),
        not on the 0 m default: the exports' absolute heights come from it."""
        if not isinstance(data, dict):
            return data
        environment, target = data.get("environment"), data.get("target")
        terrain = environment.get("terrain") if isinstance(environment, dict) else None
        dem_id = terrain.get("dem_id") if isinstance(terrain, dict) else None
        if dem_id is not None and isinstance(target, dict) and "alt_m" not in target:
            return {**data, "target": {**target, "alt_m": None}}
        return data


class VehicleState(Strict):
    """The vehicle's measured state, ENU about the target."""

    position_m: Vec3 = Field(
        description="Current position, ENU metres from the target on the ground"
    )
    velocity_mps: Vec3 = Field(description="Current ENU velocity over the ground, m/s")
    pitch_rad: float = Field(
        ge=-1.5708,
        le=1.5708,
        description="Current pitch theta (eq. 6), rad; positive tilts thrust forward",
    )


class ReplanRequest(Strict):
    """Re-plan from the current state along a stored plan, optionally with new wind."""

    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "state": {
                        "position_m": [22.0, -22.0, 23.0],
                        "velocity_mps": [-5.0, 5.0, -2.0],
                        "pitch_rad": 0.9,
                    },
                    "wind": {"speed_mps": 4.0, "from_bearing_deg": 150.0},
                }
            ]
        }
    )

    state: VehicleState = Field(description="The vehicle's state now, from which to re-plan")
    wind: UniformWind | None = Field(
        None, description="The wind measured now; null keeps the stored plan's wind"
    )
    risk: RiskSettings = Field(
        default_factory=lambda: NO_RISK,
        description="Off unless asked; the uncertainty is the stored plan's",
    )
