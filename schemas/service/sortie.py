"""Sorties: drops along a fire line, several per vehicle, several vehicles, as one request.

A :class:`SortieRequest` gives the fire line (GeoJSON on WGS84), the side to hold,
the vehicles with their bases, and the settings every drop's plan shares; a
:class:`Sortie` answers with each drop's target and plan, each vehicle's timeline,
the line covered and the rate. The checks that need several fields (a line that
crosses itself, a base too far for the endurance, too many drops) are the sortie
package's (``sortie.lay_out``), worded as these fields.
"""

from __future__ import annotations

import math
from datetime import datetime
from typing import Annotated, Any, Literal, cast

from pydantic import ConfigDict, Field, field_validator
from pydantic.config import JsonDict

from schemas.core.base import Output, Strict
from schemas.core.enums import PlanStatus
from schemas.request.fire_zone import ConventionalSettings, FireZone
from schemas.request.plan_request import (
    Constraints,
    Environment,
    Nodes,
    Payload,
    Safety,
    Start,
    Vehicle,
    Weights,
)
from schemas.request.risk_settings import RiskSettings, TruthModel, Uncertainty
from schemas.request.site import LineStringGeometry, PolygonGeometry
from schemas.request.verdict import VerdictSettings

MAX_SORTIE_DROPS = 500
"""Drops one sortie may plan: a longer line needs a larger spacing, or two sorties."""
MAX_SORTIE_VEHICLES = 20

FireLine = Annotated[LineStringGeometry | PolygonGeometry, Field(discriminator="type")]
"""The fire line: GeoJSON on WGS84 ([lon, lat] positions). Its fit (a line of two distinct
positions at least, a closed ring that does not cross itself, positions in range) is
checked by ``sortie.line``: ``fire_line.coordinates`` in CROSS_FIELD_RULES."""


class BasePoint(Strict):
    """Where a vehicle takes off, refills and lands, on WGS84 (on the site's ground)."""

    lat_deg: float = Field(ge=-90.0, le=90.0, description="WGS84 latitude, degrees north")
    lon_deg: float = Field(ge=-180.0, le=180.0, description="WGS84 longitude, degrees east")


class SortieVehicle(Strict):
    """One vehicle of the sortie: airframe, payload, base, and how it flies between drops."""

    name: str = Field(min_length=1, max_length=40, description="The crew's name for it")
    vehicle: Vehicle = Field(default_factory=Vehicle, description="The multicopter (as a plan's)")
    payload: Payload = Field(description="What it drops on each trip (as a plan's)")
    base: BasePoint = Field(description="Its base or refill point")
    cruise_speed_mps: float = Field(
        10.0, ge=0.5, le=60.0, description="Ground speed of the transit legs to and from drops"
    )
    refill_s: float = Field(
        60.0, ge=0.0, le=86400.0, description="Time on the ground at the base between trips"
    )
    endurance_s: float = Field(
        900.0,
        ge=10.0,
        le=86400.0,
        description="Flight time per battery: each trip (out, the drop, back) must fit it; "
        "the battery is changed during the refill",
    )


class DropSettings(Strict):
    """What every drop's plan shares, as a plan request has it (the vehicle, payload,
    environment and target are the sortie's; the heading is the route's)."""

    start: Start = Field(default_factory=Start, description="Where each manoeuvre begins")
    constraints: Constraints = Field(
        default_factory=Constraints,
        description="Clearance; a heading given here overrides the route's preference",
    )
    weights: Weights = Field(default_factory=Weights, description="Weights of the cost J (eq. 15)")
    nodes: Nodes = Field(default_factory=Nodes, description="Discretisation (eq. 12)")
    safety: Safety = Field(default_factory=Safety, description="As a plan's")
    uncertainty: Uncertainty = Field(default_factory=Uncertainty, description="As a plan's")
    risk: RiskSettings = Field(
        default_factory=lambda: RiskSettings(samples=0),
        description="Each drop's Monte Carlo (default off in a sortie: samples 0)",
    )
    truth_model: TruthModel = Field(default_factory=TruthModel, description="As a plan's")
    verdict: VerdictSettings = Field(default_factory=VerdictSettings, description="As a plan's")
    fire_zone: FireZone = Field(default_factory=FireZone, description="As a plan's")
    conventional: ConventionalSettings = Field(
        default_factory=ConventionalSettings, description="As a plan's"
    )


EXAMPLE: dict[str, Any] = {
    "fire_line": {"type": "LineString", "coordinates": [[14.4378, 50.0755], [14.44198, 50.0755]]},
    "hold_side": "right",
    "spacing_m": 100.0,
    "vehicles": [
        {
            "name": "alpha",
            "payload": {"mass_kg": 0.85},
            "base": {"lat_deg": 50.0719, "lon_deg": 14.4399},
        },
        {
            "name": "bravo",
            "payload": {"mass_kg": 0.85},
            "base": {"lat_deg": 50.0719, "lon_deg": 14.4399},
        },
    ],
    "drop": {"risk": {"samples": 0}},
}
"""A 300 m line, two vehicles at a base 400 m south of it."""


class SortieRequest(Strict):
    """A fire line to hold with one or more vehicles, each refilling at its base."""

    model_config = ConfigDict(json_schema_extra={"examples": [cast(JsonDict, EXAMPLE)]})

    name: str | None = Field(None, min_length=1, max_length=80, description="Free text")
    fire_line: FireLine = Field(description="The line to hold: a LineString or a Polygon")
    hold_side: Literal["left", "right"] = Field(
        description="The side of the line (looking along its direction) the drops go on: "
        "the side the fire advances toward"
    )
    spacing_m: float | None = Field(
        None,
        ge=1.0,
        le=100000.0,
        description="Line length per drop, along the line; null: the payload's footprint "
        "(docs/sorties.md)",
    )
    offset_m: float = Field(
        10.0, ge=0.0, le=1000.0, description="How far the targets lie off the line, held side"
    )
    heading_tolerance_deg: float = Field(
        45.0,
        ge=0.0,
        le=180.0,
        description="Each dive's heading within this of the route's preferred approach",
    )
    environment: Environment = Field(
        default_factory=Environment, description="Wind, terrain, obstacles (as a plan's)"
    )
    vehicles: list[SortieVehicle] = Field(
        min_length=1, max_length=MAX_SORTIE_VEHICLES, description="The vehicles, names unique"
    )
    drop: DropSettings = Field(
        default_factory=DropSettings, description="What every drop's plan shares"
    )
    fire_advance_mps: float | None = Field(
        None,
        ge=0.001,
        le=100.0,
        description="The fire reaches the line's points in turn from its first point at this "
        "speed, from the sortie's start: each drop is due by then (a soft time window; a late "
        "drop is said in its reason); null: no windows",
    )


SortieDropStatus = PlanStatus | Literal["failed", "pending"]


class SortieTarget(Output):
    lat_deg: float = Field(description="WGS84 latitude")
    lon_deg: float = Field(description="WGS84 longitude")


class SortieDrop(Output):
    """One drop: where, by whom, its plan, and when."""

    index: int = Field(description="Drop number along the line, from 0")
    vehicle: str = Field(description="The vehicle that flies it")
    trip: int = Field(description="Its trip number in that vehicle's sortie, from 0")
    target: SortieTarget = Field(description="Where the payload is aimed")
    along_m: float = Field(description="Its place along the line, from the line's start")
    approach_bearing_deg: float = Field(description="The route's preferred heading")
    plan_id: str | None = Field(description="The drop's plan (GET /v1/plans/{id})")
    status: SortieDropStatus = Field(description="The plan's status, or failed / pending")
    reason: str | None = Field(None, description="Why it is not optimal, in words")
    heading_deg: float | None = Field(None, description="The plan's heading")
    start_s: float | None = Field(None, description="When its manoeuvre starts, sortie time")
    release_s: float | None = Field(None, description="When its payload leaves, sortie time")
    exposure_s: float | None = Field(None, description="Its time in the fire zone")


SortieEventKind = Literal["leave_base", "start_drop", "release", "end_drop", "at_base", "refilled"]


class SortieEvent(Output):
    t_s: float = Field(description="Seconds from the sortie's start")
    event: SortieEventKind = Field(description="What happens")
    drop: int | None = Field(None, description="The drop it belongs to")


class VehicleTimeline(Output):
    vehicle: str = Field(description="The vehicle's name")
    events: list[SortieEvent] = Field(description="Its events in time order")
    transit_s: float = Field(description="Time on the transit legs")
    manoeuvre_s: float = Field(description="Time in the drops' manoeuvres")
    refill_s: float = Field(description="Time refilling between trips")
    end_s: float = Field(description="Back at the base after its last trip")


class SortieLimits(Output):
    """What limits the rate: the critical vehicle's time, by what it is spent on."""

    limiting: Literal["transit", "refill", "manoeuvre", "endurance"] = Field(
        description="The largest share, or endurance when it turned drops away"
    )
    transit_s: float = Field(description="The critical vehicle's time on transit legs")
    refill_s: float = Field(description="The critical vehicle's time refilling")
    manoeuvre_s: float = Field(description="The critical vehicle's time in the drops")
    words: str = Field(description="The same, and what would raise the rate")


class Sortie(Output):
    """A planned sortie: every drop, every vehicle's timeline, the line covered and the rate."""

    id: str | None = Field(None, description="The sortie's id")
    created_at: datetime | None = Field(None, description="When it was accepted (UTC)")
    status: Literal["complete", "partial", "failed"] = Field(
        description="complete: every drop planned optimal; partial: some not; failed: none"
    )
    request: SortieRequest = Field(description="The request as validated")
    origin: SortieTarget = Field(description="The local frame's origin: the line's first point")
    line_length_m: float = Field(description="Length of the fire line")
    spacing_m: float = Field(description="Line per drop, as asked or from the footprint")
    drops: list[SortieDrop] = Field(description="The drops, in order along the line")
    timeline: list[VehicleTimeline] = Field(description="Per vehicle")
    covered_m: float = Field(description="Line covered by the drops that were planned")
    duration_s: float = Field(description="From the first take-off to the last vehicle back")
    rate_m_per_h: float = Field(description="covered_m per hour of duration_s")
    exposure_s: float = Field(description="Time in the fire zone, summed over drops")
    limits: SortieLimits = Field(description="What limits the rate")
    timings: dict[str, float] = Field(
        default_factory=dict, description="routing_ms, ocp_ms (summed over drops), total_ms"
    )

    @field_validator("rate_m_per_h")
    @classmethod
    def _finite(cls, rate: float) -> float:
        return rate if math.isfinite(rate) else 0.0


class SortieJob(Output):
    """A sortie being planned: poll ``location`` until it answers 200."""

    id: str = Field(description="The sortie's id")
    state: Literal["running", "done", "failed"] = Field(description="running, done or failed")
    created_at: datetime = Field(description="When the service accepted it (UTC)")
    location: str = Field(description="Path to poll")
    drops_total: int = Field(description="Drops to plan")
    drops_done: int = Field(description="Drops planned so far")
