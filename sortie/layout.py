"""A sortie laid out before any OCP: the line, its targets, the legs, the routes, each
drop's plan request.

Each drop's approach heading is the route's: the bearing of the leg in, from the
vehicle's base to the target, within ``heading_tolerance_deg`` (a heading sector
about it; 0 fixes it, 180 leaves it free). A gradual release (pump, bucket) is laid
along the line instead: its heading is the line's direction there, whichever way
is nearer the leg in. A heading in ``drop.constraints`` overrides both.

Before planning the legs are estimates: the start ``d = drop.start.distance_m``
behind the target on the preferred heading, the end as far past it, the manoeuvre
``2 d / v_nd`` (eq. 4's level speed, loaded). Transit legs are flown at
``cruise_speed_mps`` over the horizontal distance (the climb to the start height
is taken as flown within it).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

import schemas
from planner import Scenario, vehicle_envelope
from sortie.errors import SortieInputError
from sortie.line import LocalLine, local_line
from sortie.routing import Legs, Routes, route
from sortie.targets import Target, place_targets, spacing_of


@dataclass(frozen=True)
class Drop:
    """One drop as laid out: its target, vehicle, trip and plan request."""

    target: Target
    vehicle: int
    trip: int
    approach_bearing_deg: float
    request: schemas.PlanRequest


@dataclass(frozen=True)
class Layout:
    request: schemas.SortieRequest
    line: LocalLine
    spacing_m: float
    bases: np.ndarray
    """(vehicles, 2) local metres."""
    drops: list[Drop]
    orders: list[list[int]]
    routing_ms: float

    def to_dict(self) -> dict[str, Any]:
        """What a store keeps beside the request to lay it out again the same."""
        return {"orders": self.orders, "routing_ms": self.routing_ms}


def bearing_deg(vector: np.ndarray) -> float:
    """Compass bearing of a local (east, north) vector."""
    return math.degrees(math.atan2(float(vector[0]), float(vector[1]))) % 360.0


def unit(bearing: float) -> np.ndarray:
    b = math.radians(bearing)
    return np.array([math.sin(b), math.cos(b)])


def _angle(a: float, b: float) -> float:
    return abs((a - b + 180.0) % 360.0 - 180.0)


def preferred_bearing(vehicle: schemas.SortieVehicle, base: np.ndarray, target: Target) -> float:
    """The heading the route prefers for this drop (module docstring)."""
    leg_in = bearing_deg(target.xy - base) if np.linalg.norm(target.xy - base) > 1e-6 else 0.0
    if vehicle.payload.release.model == "immediate":
        return leg_in
    along = bearing_deg(target.tangent)
    return along if _angle(along, leg_in) <= 90.0 else (along + 180.0) % 360.0


def heading_rule(
    request: schemas.SortieRequest, vehicle: schemas.SortieVehicle, bearing: float
) -> schemas.Constraints:
    given = request.drop.constraints
    if given.heading_deg is not None or given.heading_sector_deg is not None:
        return given
    tolerance = request.heading_tolerance_deg
    if vehicle.payload.release.model != "immediate" or tolerance == 0.0:
        return given.model_copy(update={"heading_deg": round(bearing, 6)})
    if tolerance >= 180.0:
        return given
    sector = schemas.HeadingSector(
        min_deg=round((bearing - tolerance) % 360.0, 6),
        max_deg=round((bearing + tolerance) % 360.0, 6),
    )
    return given.model_copy(update={"heading_sector_deg": sector})


def ground_alt_m(request: schemas.SortieRequest, xy: np.ndarray) -> float | None:
    """The target's ground on the site's plane through the line's first point (ellipsoidal,
    that point at 0 m); None with a DEM (the planner reads it there)."""
    terrain = request.environment.terrain
    if terrain.dem_id is not None:
        return None
    r = terrain.grade_percent / 100.0 * unit(terrain.uphill_bearing_deg)
    return round(float(r @ xy), 3)


def drop_request(
    request: schemas.SortieRequest, vehicle: schemas.SortieVehicle, target: Target, bearing: float
) -> schemas.PlanRequest:
    settings = request.drop
    return schemas.PlanRequest(
        vehicle=vehicle.vehicle,
        payload=vehicle.payload,
        environment=request.environment,
        start=settings.start,
        constraints=heading_rule(request, vehicle, bearing),
        weights=settings.weights,
        nodes=settings.nodes,
        safety=settings.safety,
        uncertainty=settings.uncertainty,
        risk=settings.risk,
        truth_model=settings.truth_model,
        verdict=settings.verdict,
        fire_zone=settings.fire_zone,
        conventional=settings.conventional,
        target=schemas.GeodeticPoint(
            lat_deg=round(target.lat_deg, 9),
            lon_deg=round(target.lon_deg, 9),
            alt_m=ground_alt_m(request, target.xy),
        ),
        name=f"{request.name or 'sortie'}: drop {target.index} ({vehicle.name})",
    )


def manoeuvre_estimate_s(request: schemas.SortieRequest, vehicle: schemas.SortieVehicle) -> float:
    scenario = Scenario.from_request(
        schemas.PlanRequest(vehicle=vehicle.vehicle, payload=vehicle.payload)
    )
    v_nd = vehicle_envelope(scenario.vehicle, scenario.payload.mass_kg).loaded.v_nd_mps or 1.0
    return 2.0 * request.drop.start.distance_m / max(v_nd, 1.0)


def estimated_legs(
    request: schemas.SortieRequest, bases: np.ndarray, targets: list[Target]
) -> tuple[Legs, np.ndarray]:
    """The legs before planning (module docstring) and the preferred bearings (V, D)."""
    d = request.drop.start.distance_m
    shape = (len(request.vehicles), len(targets))
    out, man, back, bearings = (np.zeros(shape) for _ in range(4))
    for v, vehicle in enumerate(request.vehicles):
        m = manoeuvre_estimate_s(request, vehicle)
        for j, target in enumerate(targets):
            bearings[v, j] = preferred_bearing(vehicle, bases[v], target)
            x_t = unit(bearings[v, j])
            out[v, j] = np.linalg.norm(target.xy - d * x_t - bases[v]) / vehicle.cruise_speed_mps
            back[v, j] = np.linalg.norm(target.xy + d * x_t - bases[v]) / vehicle.cruise_speed_mps
            man[v, j] = m
    refill = np.array([v.refill_s for v in request.vehicles])
    endurance = np.array([v.endurance_s for v in request.vehicles])
    due = None
    if request.fire_advance_mps is not None:
        due = np.array([t.along_m / request.fire_advance_mps for t in targets])
    return Legs(out, man, back, refill, endurance, due), bearings


def _check_vehicles(request: schemas.SortieRequest) -> None:
    names = [v.name for v in request.vehicles]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise SortieInputError(
            "vehicles",
            f"names {repeated[0]!r} more than once: give each vehicle its own name",
            repeated[0],
        )


def _check_reach(request: schemas.SortieRequest, legs: Legs, targets: list[Target]) -> None:
    """Refuse a drop no vehicle's endurance reaches: which, how long its trip, what to change."""
    allowed = legs.allowed
    for j in np.flatnonzero(~allowed.any(axis=0)):
        trips = legs.trip_s[:, j]
        v = int(np.argmin(trips - legs.endurance_s))
        vehicle = request.vehicles[v]
        raise SortieInputError(
            "vehicles",
            f"no vehicle can fly drop {j} ({targets[j].along_m:.0f} m along the line): vehicle "
            f"{vehicle.name!r}'s trip there and back takes {trips[v]:.0f} s at "
            f"{vehicle.cruise_speed_mps:g} m/s (out {legs.out_s[v, j]:.0f} s, the manoeuvre "
            f"{legs.manoeuvre_s[v, j]:.0f} s, back {legs.back_s[v, j]:.0f} s), over its "
            f"endurance_s of {vehicle.endurance_s:g} s. Move its base nearer the line, raise "
            "endurance_s or cruise_speed_mps, or hold a shorter line",
            vehicle.endurance_s,
            round(float(trips[v]), 1),
        )


def lay_out(request: schemas.SortieRequest, stored: dict[str, Any] | None = None) -> Layout:
    """The sortie before any OCP; raises :class:`SortieInputError` for a request that cannot be
    flown. ``stored`` (a layout's ``to_dict``) gives the routes found before: the same drops."""
    _check_vehicles(request)
    line = local_line(request.fire_line)
    spacing = spacing_of(request)
    targets = place_targets(line, spacing, request.hold_side, request.offset_m)
    bases = np.array([line.to_local(v.base.lat_deg, v.base.lon_deg) for v in request.vehicles])
    legs, bearings = estimated_legs(request, bases, targets)
    _check_reach(request, legs, targets)
    if stored is not None:
        routes = Routes(stored["orders"], 0, float(stored.get("routing_ms", 0.0)))
    else:
        routes = route(legs)
    drops: list[Drop | None] = [None] * len(targets)
    for v, order in enumerate(routes.orders):
        vehicle = request.vehicles[v]
        for trip, j in enumerate(order):
            bearing = float(bearings[v, j])
            plan = drop_request(request, vehicle, targets[j], bearing)
            drops[j] = Drop(targets[j], v, trip, bearing, plan)
    assert all(d is not None for d in drops), "the routing left a drop out"
    return Layout(
        request, line, spacing, bases, [d for d in drops if d], routes.orders, routes.wall_ms
    )


def timed_lay_out(request: schemas.SortieRequest) -> tuple[Layout, float]:
    started = time.perf_counter()
    layout = lay_out(request)
    return layout, (time.perf_counter() - started) * 1e3
