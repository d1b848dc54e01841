"""The planner's view of a request: frozen dataclasses built from a validated PlanRequest.

``schemas`` is the only validator of field types and ranges. ``Scenario.from_request``
converts a validated request; ``Scenario.from_dict`` validates a mapping with the
schema first and turns a refusal into a :class:`ScenarioError` worded as the
service words it. Physics checks that need more than one field (can it hover?
does the crosswind eat the thrust?) live in :mod:`planner.model.feasibility`.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError

import schemas
from planner.model.airframe import TruthModel
from planner.model.errors import FieldError, ScenarioError
from planner.model.release import ImmediateRelease, Release, release_from_fields
from planner.model.vehicle import Vehicle

Model = TypeVar("Model", bound=BaseModel)


@dataclass(frozen=True)
class Payload:
    mass_kg: float
    release: Release = field(default_factory=ImmediateRelease)


@dataclass(frozen=True)
class Wind:
    """Uniform wind parallel to the terrain; the bearing is where it blows FROM.

    ``profile`` is the request's ``schemas.WindProfile`` as JSON (None: uniform);
    :mod:`planner.airspace.wind_profile` reads it."""

    speed_mps: float = 0.0
    from_bearing_deg: float = 0.0
    profile: Mapping[str, Any] | None = None


@dataclass(frozen=True)
class Terrain:
    """The plane through the target: grade (100 % = 45 degrees) and uphill bearing; or the
    stored DEM ``dem_id`` names (``schemas.Terrain``), which the caller reads and hands to
    ``Planner.plan`` as ``dems``."""

    grade_percent: float = 0.0
    uphill_bearing_deg: float = 0.0
    dem_id: str | None = None


@dataclass(frozen=True)
class Environment:
    """Wind and terrain; ``obstacles`` is the request's GeoJSON FeatureCollection as JSON
    (``schemas.Obstacles``; :mod:`planner.airspace.obstacles` reads it)."""

    wind: Wind = field(default_factory=Wind)
    terrain: Terrain = field(default_factory=Terrain)
    obstacles: Mapping[str, Any] | None = None


@dataclass(frozen=True)
class Start:
    """Start point: d behind the target along the heading, h above it, speed along it; or
    the bearing at which it lies from the target, or a WGS84 point (``schemas.GeodeticStart``
    as JSON), which :mod:`planner.terrain.request` turns into the ENU fields."""

    distance_m: float = 40.0
    altitude_m: float = 25.0
    speed_mps: float = 0.0
    bearing_from_target_deg: float | None = None
    position: Mapping[str, Any] | None = None


@dataclass(frozen=True)
class Constraints:
    """h_min of eq. 18 and the heading rule: free, fixed, or a clockwise sector."""

    min_clearance_m: float = 3.0
    heading_deg: float | None = None
    heading_sector_deg: tuple[float, float] | None = None


@dataclass(frozen=True)
class Weights:
    """w_t, w_pz, w_vx of eq. 15."""

    time: float = 1.0
    release_altitude: float = 1.0
    release_speed: float = 1.0


@dataclass(frozen=True)
class Nodes:
    """Shooting intervals per stage: N_app, N_rel, N_rec."""

    approach: int = 40
    release: int = 10
    recovery: int = 40


@dataclass(frozen=True)
class Safety:
    """What the plan must survive: ``failsafe = "stuck_payload"`` adds the branch of a
    release that fails (the OCP's failure branch, docs/design.md)."""

    failsafe: str = "none"
    max_ground_contact_probability: float | None = None
    confidence: float = 0.95

    @property
    def stuck_payload(self) -> bool:
        return self.failsafe == "stuck_payload"


@dataclass(frozen=True)
class RiskSettings:
    """The plan's Monte Carlo (:mod:`planner.risk`): ``samples`` (0: none), its ``seed``,
    how many of the sampled closed-loop flights the plan carries, and the re-planning
    closed loop's rate (0: off) and samples."""

    samples: int = schemas.DEFAULT_RISK_SAMPLES
    seed: int = 1
    sample_flights: int = 0
    replan_hz: float = 0.0  # the re-planning closed loop (planner.replan.closed_loop); 0: off
    replan_samples: int = schemas.DEFAULT_REPLAN_SAMPLES


@dataclass(frozen=True)
class FireZone:
    """The fire as a cylinder about the target (``schemas.FireZone``): ``radius_m`` (None:
    :func:`planner.model.fire_zone.zone_of`), the plume's height above the terrain,
    and whether the release and recovery must keep out of it."""

    radius_m: float | None = None
    plume_height_m: float = schemas.DEFAULT_PLUME_HEIGHT_M
    keep_out: bool = False


@dataclass(frozen=True)
class ConventionalSettings:
    """Whether the plan carries the conventional drop, and with its trajectory."""

    enabled: bool = True
    trajectory: bool = True


@dataclass(frozen=True)
class VerdictSettings:
    """The go/no-go verdict's thresholds (``schemas.VerdictSettings``): carried to the plan,
    where ``flight.finish`` reads them; the planner itself does not."""

    max_ground_contact_probability: float = schemas.DEFAULT_MAX_GROUND_CONTACT_PROBABILITY
    require_stuck_payload_survival: bool | None = None
    require_flight_stack: str | None = None
    max_cep90_m: float | None = None


@dataclass(frozen=True)
class Target:
    """The target's geodetic position (``schemas.GeodeticPoint``): WGS84 latitude and
    longitude, and its ground's height ``alt_m`` above the ``alt_datum``."""

    lat_deg: float
    lon_deg: float
    alt_m: float | None = 0.0
    """None: the site's DEM gives it (:mod:`planner.terrain.request`)."""
    alt_datum: str = "ellipsoid"


@dataclass(frozen=True)
class Scenario:
    """One drop to plan; ``uncertainty`` holds the request's uncertainty fields by name
    (``planner.risk.Uncertainty.from_dict`` reads them; empty: the defaults)."""

    payload: Payload
    vehicle: Vehicle = field(default_factory=Vehicle)
    environment: Environment = field(default_factory=Environment)
    start: Start = field(default_factory=Start)
    constraints: Constraints = field(default_factory=Constraints)
    weights: Weights = field(default_factory=Weights)
    nodes: Nodes = field(default_factory=Nodes)
    safety: Safety = field(default_factory=Safety)
    uncertainty: Mapping[str, Any] = field(default_factory=dict)
    truth_model: TruthModel = field(default_factory=TruthModel)
    """What the re-flight and the Monte Carlo fly (:mod:`planner.model.airframe`)."""
    risk: RiskSettings = field(default_factory=RiskSettings)
    fire_zone: FireZone = field(default_factory=FireZone)
    conventional: ConventionalSettings = field(default_factory=ConventionalSettings)
    verdict: VerdictSettings = field(default_factory=VerdictSettings)
    target: Target | None = None
    name: str | None = None
    """The operator's name for the plan, carried through."""
    within_envelope: bool = False
    """The conventional drop's OCP (``ProblemShape.envelope``): the planner's own flag,
    not a request field (:meth:`to_request` leaves it out)."""
    site: Any = field(default=None, compare=False, repr=False)
    """The ground of ``environment.terrain.dem_id``, a ``planner.terrain.site.Site`` the
    planner attaches from the DEM its caller handed it (None: the plane). Not a request
    field (:meth:`to_request` leaves it out)."""
    start_given: Mapping[str, Any] | None = field(default=None, compare=False, repr=False)
    """A start given in WGS84 (``position``) or as ``bearing_from_target_deg``, as given, and
    the notes of its conversion (:func:`planner.terrain.request.scenario_in_enu`): the
    plan's ``start_conversion``. Not a request field: the request has the ENU start."""
    airspace: Any = field(default=None, compare=False, repr=False)
    """``environment.obstacles`` in ENU about the target, a
    ``planner.airspace.corridor.Airspace`` the planner attaches (None: no obstacles)."""

    @property
    def ground_per_heading(self) -> bool:
        """Whether what a plan keeps clear of depends on its heading (a DEM, obstacles):
        its heading is then searched at fixed headings, each with its own corridor."""
        return self.site is not None or self.airspace is not None

    @property
    def loaded_mass_kg(self) -> float:
        return self.vehicle.mass_kg + self.payload.mass_kg

    @property
    def release_intervals(self) -> int:
        """N_rel: zero for a model whose release is a mass step (the immediate one)."""
        return self.payload.release.stage_intervals(self.nodes.release)

    def with_wind(self, wind: Wind) -> Scenario:
        return replace(self, environment=replace(self.environment, wind=wind))

    @classmethod
    def from_request(cls, request: schemas.PlanRequest) -> Scenario:
        """The scenario of a request the schema has validated (no checks here: it made them)."""
        env, rules = request.environment, request.constraints
        sector = rules.heading_sector_deg
        return cls(
            payload=Payload(request.payload.mass_kg, _release(request.payload.release)),
            vehicle=vehicle_of(request.vehicle),
            environment=Environment(
                _plain(Wind, env.wind),
                _plain(Terrain, env.terrain),
                None if env.obstacles is None else env.obstacles.model_dump(),
            ),
            start=_plain(Start, request.start),
            constraints=Constraints(
                rules.min_clearance_m,
                rules.heading_deg,
                None if sector is None else (sector.min_deg, sector.max_deg),
            ),
            weights=_plain(Weights, request.weights),
            nodes=_plain(Nodes, request.nodes),
            safety=_plain(Safety, request.safety),
            uncertainty=request.uncertainty.model_dump(),
            truth_model=_plain(TruthModel, request.truth_model),
            risk=_plain(RiskSettings, request.risk),
            fire_zone=_plain(FireZone, request.fire_zone),
            conventional=_plain(ConventionalSettings, request.conventional),
            verdict=_plain(VerdictSettings, request.verdict),
            target=None if request.target is None else _plain(Target, request.target),
            name=request.name,
        )

    def to_request(self) -> dict[str, Any]:
        """The request of this scenario with every default filled in, as JSON
        (``schemas.PlanRequest`` dumped): what a plan carries."""
        out = _as_dict(replace(self, site=None, airspace=None))
        out.pop("site")  # the DEM's ground: the request names it by environment.terrain.dem_id
        out.pop("airspace")  # environment.obstacles in ENU: the request has them as GeoJSON
        out.pop("within_envelope")  # the planner's own flag (the conventional drop's OCP)
        out.pop("start_given")  # what a WGS84 start was: the plan's start_conversion
        sector = out["constraints"]["heading_sector_deg"]
        if sector is not None:
            out["constraints"]["heading_sector_deg"] = {"min_deg": sector[0], "max_deg": sector[1]}
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any] | schemas.PlanRequest) -> Scenario:
        """Validate ``data`` with ``schemas.PlanRequest``, then convert it (:meth:`from_request`).

        Raises
        ------
        ScenarioError
            Naming the first field the schema refuses (all of them in ``errors``).
        """
        return cls.from_request(validated(schemas.PlanRequest, data))


def validated(model: type[Model], data: Any) -> Model:
    """``model.model_validate(data)``, with a refusal raised as a :class:`ScenarioError`."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        errors = [
            FieldError(e.loc, e.message, e.value, e.limit)
            for e in schemas.field_errors(exc.errors(), data)
        ]
        first = errors[0]
        raise ScenarioError(first.loc, first.message, first.value, first.limit, errors) from None


@dataclass(frozen=True)
class VehicleState:
    """The vehicle's measured state, ENU about the target (``schemas.VehicleState``)."""

    position_m: tuple[float, float, float]
    velocity_mps: tuple[float, float, float]
    pitch_rad: float


@dataclass(frozen=True)
class ReplanInputs:
    """What a re-plan is asked (``schemas.ReplanRequest``): the vehicle's state, the wind
    now (None: the previous plan's) and the new plan's risk settings (none unless asked:
    a re-plan must be fast)."""

    state: VehicleState
    wind: Wind | None = None
    risk: RiskSettings = field(default_factory=lambda: RiskSettings(samples=0))

    @classmethod
    def from_request(cls, request: schemas.ReplanRequest) -> ReplanInputs:
        """The inputs of a request the schema has validated (no checks here: it made them)."""
        state = request.state
        return cls(
            VehicleState(
                tuple(state.position_m),  # type: ignore[arg-type]
                tuple(state.velocity_mps),  # type: ignore[arg-type]
                state.pitch_rad,
            ),
            None if request.wind is None else _plain(Wind, request.wind),
            _plain(RiskSettings, request.risk),
        )


def vehicle_of(vehicle: schemas.Vehicle) -> Vehicle:
    """The planner's vehicle of a validated ``schemas.Vehicle``."""
    return _plain(Vehicle, vehicle)


def _plain(cls: type, section: BaseModel) -> Any:
    """The dataclass ``cls`` of a flat schema section with the same field names."""
    return cls(**section.model_dump())


def _release(release: schemas.ImmediateRelease | schemas.PumpRelease | schemas.BucketRelease):
    """The planner's release model of a validated release section (from the registry)."""
    return release_from_fields(release.model, release.model_dump())


_SCALARS = frozenset({str, int, float, bool, type(None)})


def _as_dict(value: Any) -> Any:
    """``dataclasses.asdict`` of a scenario, the scalars shared instead of deep-copied:
    asdict costs a visible share of a warm re-plan, and a scenario's leaves are all
    immutable."""
    kind = type(value)
    if kind in _SCALARS:
        return value
    if hasattr(kind, "__dataclass_fields__"):
        return {name: _as_dict(getattr(value, name)) for name in _field_names(kind)}
    if kind is dict:
        return {k: _as_dict(v) for k, v in value.items()}
    if kind is list or kind is tuple:
        return kind(_as_dict(v) for v in value)
    return copy.deepcopy(value)


_FIELD_NAMES: dict[type, tuple[str, ...]] = {}


def _field_names(kind: type) -> tuple[str, ...]:
    if kind not in _FIELD_NAMES:
        _FIELD_NAMES[kind] = tuple(f.name for f in fields(kind))
    return _FIELD_NAMES[kind]
