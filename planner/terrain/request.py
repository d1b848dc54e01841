"""A request's geodetic target and start as today's ENU fields.

:func:`enu_request` takes a validated ``schemas.PlanRequest`` whose target
is a WGS84 point (its ground's height given, or null: from the DEM) and
whose start is a WGS84 point (``start.position``) or a bearing from the
target (``start.bearing_from_target_deg``), and returns the same request in
the fields every plan is made of: ``start.distance_m``, ``start.altitude_m``
(when the point gives its height), ``constraints.heading_deg`` (from the
start towards the target) and ``target.alt_m``. A request with neither comes
back unchanged. The result is validated again, so a start too far or too low
is refused in the schema's words, naming the geodetic field it came from.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from pydantic import ValidationError

import schemas
from planner.model.scenario import Scenario
from planner.terrain import geoid
from planner.terrain.coordinates import (
    REQUEST_DATUMS,
    AbsoluteHeight,
    Origin,
    bearing_distance,
    ellipsoidal_m,
    enu_of,
)
from planner.terrain.errors import SiteError
from planner.terrain.surface import Surface

EGM2008_AS_EGM96 = (
    "the target's height is the DEM's EGM2008 height written as EGM96 AMSL (amsl): "
    "PROJ has no EGM2008 grid here; the two geoids differ by decimetres (metres in high "
    "mountains), which moves absolute heights only, not the plan"
)


@dataclass(frozen=True)
class EnuRequest:
    """The request in ENU fields, and what the conversion had to assume (in words)."""

    request: schemas.PlanRequest
    notes: tuple[str, ...] = ()


def enu_request(request: schemas.PlanRequest, surface: Surface | None = None) -> EnuRequest:
    """``request`` with its geodetic target height and start as ENU fields; ``surface`` (the
    site's DEM about the target) gives a target height left null. Raises
    :class:`SiteError`."""
    start, target = request.start, request.target
    geodetic_start = start.position is not None or start.bearing_from_target_deg is not None
    needs_height = target is not None and target.alt_m is None
    if not geodetic_start and not needs_height:
        return EnuRequest(request)
    data = request.model_dump()
    notes: list[str] = []
    if needs_height:
        assert target is not None
        data["target"].update(_target_height(target, surface, notes))
    if geodetic_start:
        _refuse_heading_rules(request)
        data["start"].update(bearing_from_target_deg=None, position=None)
        if start.bearing_from_target_deg is not None:
            heading = (start.bearing_from_target_deg + 180.0) % 360.0
        else:
            if data["target"] is None:
                raise SiteError("start.position", "needs the request's target (its WGS84 position)")
            target_point = schemas.GeodeticPoint.model_validate(data["target"])
            heading, enu_start = _start_from_point(request, target_point)
            data["start"].update(enu_start)
        data["constraints"]["heading_deg"] = round(heading, 9)
    return EnuRequest(_validated(data, request), tuple(notes))


def dem_target_height(target: Any, surface: Surface) -> tuple[dict[str, Any], tuple[str, ...]]:
    """The ``alt_m`` and ``alt_datum`` of a target whose height the DEM gives, and the notes
    of its conversion (an EGM2008 height without the EGM2008 grid)."""
    notes: list[str] = []
    return _target_height(target, surface, notes), tuple(notes)


TARGET_HEIGHT_TOLERANCE_M = 10.0
"""A target's given ground height may differ from the DEM's there by this much (a DEM's own
vertical error is metres: SRTM's 90 % error is ~ 6-9 m), no more."""


def check_target_height(target: Any, surface: Surface) -> None:
    """A target's given ``alt_m`` agrees with the DEM's ground under it, or is refused: the
    exports' absolute heights come from it while the plan flies over the DEM's ground."""
    given = float(target.alt_m)
    if target.alt_datum == "amsl":
        if not geoid.available(geoid.EGM96):
            return  # No grid to compare with: the exports say they lack one too.
        given = float(geoid.ellipsoidal_m(target.lat_deg, target.lon_deg, given)[0])
    dem = surface.origin.h_ellipsoid_m
    if abs(given - dem) > TARGET_HEIGHT_TOLERANCE_M:
        raise SiteError(
            "target.alt_m",
            f"is {target.alt_m:g} m ({target.alt_datum}), {given - dem:+.1f} m from the DEM's "
            f"ground at the target ({surface.target_height}); they may differ by "
            f"{TARGET_HEIGHT_TOLERANCE_M:g} m at most: give alt_m null (or leave it out) to "
            "take the DEM's height, or check the height and its datum",
            target.alt_m,
            TARGET_HEIGHT_TOLERANCE_M,
        )


def _target_height(target, surface: Surface | None, notes: list[str]) -> dict:
    """The target's ``alt_m`` and ``alt_datum`` from the DEM."""
    if surface is None:
        raise SiteError(
            "target.alt_m",
            "is null, which takes the target's height from a DEM, and there is none: give "
            "the height of the target's ground or a DEM that covers it",
        )
    height = surface.target_height
    if height.datum == "ellipsoid":
        return {"alt_m": height.value_m, "alt_datum": "ellipsoid"}
    if height.datum == "egm96":
        return {"alt_m": height.value_m, "alt_datum": "amsl"}
    lat, lon = target.lat_deg, target.lon_deg
    if geoid.available(geoid.EGM2008):
        return {"alt_m": ellipsoidal_m(lat, lon, height), "alt_datum": "ellipsoid"}
    notes.append(EGM2008_AS_EGM96)
    return {"alt_m": height.value_m, "alt_datum": "amsl"}


def _refuse_heading_rules(request: schemas.PlanRequest) -> None:
    rules = request.constraints
    if rules.heading_deg is not None or rules.heading_sector_deg is not None:
        which = "position" if request.start.position is not None else "bearing_from_target_deg"
        raise SiteError(
            f"start.{which}",
            "fixes the heading (from the start towards the target): remove "
            "constraints.heading_deg and constraints.heading_sector_deg",
        )


def _start_from_point(
    request: schemas.PlanRequest, target: schemas.GeodeticPoint
) -> tuple[float, dict]:
    """The heading and the start's ENU fields of ``start.position`` about the target."""
    point = request.start.position
    assert point is not None
    target_height = AbsoluteHeight(target.alt_m or 0.0, REQUEST_DATUMS[target.alt_datum])
    start_height = None
    if point.alt_m is not None:
        start_height = AbsoluteHeight(point.alt_m, REQUEST_DATUMS[point.alt_datum])
    origin_h, start_h = _common_heights(target, target_height, point, start_height)
    origin = Origin(target.lat_deg, target.lon_deg, origin_h)
    east, north, up = enu_of(origin, point.lat_deg, point.lon_deg, start_h)
    bearing, distance = bearing_distance(float(east), float(north))
    fields: dict = {"distance_m": distance}
    if start_height is not None:
        fields["altitude_m"] = float(up)
    return (bearing + 180.0) % 360.0, fields


def _common_heights(target, target_height, point, start_height) -> tuple[float, float]:
    """The target's and the start's heights in one datum (pymap3d takes them as
    ellipsoidal: a common offset moves the ENU heights by micrometres)."""
    if start_height is None:
        return target_height.value_m, target_height.value_m
    if start_height.datum == target_height.datum:
        return target_height.value_m, start_height.value_m
    try:
        return (
            ellipsoidal_m(target.lat_deg, target.lon_deg, target_height),
            ellipsoidal_m(point.lat_deg, point.lon_deg, start_height),
        )
    except geoid.GeoidUnavailable as exc:
        raise SiteError(
            "start.position.alt_datum",
            f"differs from the target's, and converting needs the geoid: {exc}; give both "
            "heights in one datum",
            point.alt_datum,
            target.alt_datum,
        ) from None


def _validated(data: dict, original: schemas.PlanRequest) -> schemas.PlanRequest:
    """The converted request, validated; a refusal names the geodetic field it came from."""
    try:
        return schemas.PlanRequest.model_validate(data)
    except ValidationError as exc:
        first = schemas.field_errors(exc.errors(), data)[0]
        source = {
            "start.distance_m": "start.position",
            "start.altitude_m": "start.position.alt_m",
        }.get(first.loc, first.loc)
        value = f"{first.value:.2f}" if isinstance(first.value, float) else first.value
        raise SiteError(
            source,
            f"gives {first.loc} = {value}, which {first.message.split(' (got')[0]}",
            first.value,
            first.limit,
        ) from None


def scenario_in_enu(scenario: Scenario, surface: Surface | None = None) -> Scenario:
    """``scenario`` with a WGS84 start (``start.position``) or a bearing from the target
    (``start.bearing_from_target_deg``) turned into the ENU fields it plans with
    (:func:`enu_request`); what it was given and the conversion's notes are kept in
    ``start_given`` for the plan. A scenario with neither comes back as it was. Raises
    :class:`SiteError`."""
    start = scenario.start
    if start.position is None and start.bearing_from_target_deg is None:
        return scenario
    data = scenario.to_request()
    if start.position is not None:
        # The scenario's defaults are not the request's: the point gives these.
        data["start"].pop("distance_m")
        if start.position.get("alt_m") is not None:
            data["start"].pop("altitude_m")
    request = schemas.PlanRequest.model_validate(data)
    converted = enu_request(request, surface)
    enu = Scenario.from_request(converted.request)
    given = {
        "position": None if start.position is None else dict(start.position),
        "bearing_from_target_deg": start.bearing_from_target_deg,
        "notes": list(converted.notes),
    }
    return replace(
        scenario,
        start=enu.start,
        constraints=enu.constraints,
        target=enu.target,
        start_given=given,
    )
