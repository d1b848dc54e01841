"""Real coordinates in: a WGS84 target and start validate, convert to today's ENU fields, and
the planner refuses what it does not fly yet rather than ignore it."""

from __future__ import annotations

import math

import pytest
from dem_files import LAT0, LON0, UTM, ridge, site_tiff, topocentric
from hypothesis import given, settings
from hypothesis import strategies as st

import schemas
from planner import ScenarioError, check_request
from planner.terrain.dem import read_dem
from planner.terrain.errors import SiteError
from planner.terrain.request import EGM2008_AS_EGM96, enu_request
from planner.terrain.surface import surface_about

TARGET = {"lat_deg": LAT0, "lon_deg": LON0, "alt_m": 300.0, "alt_datum": "amsl"}


def _point_at(east: float, north: float) -> tuple[float, float]:
    """The WGS84 point at ENU (east, north, 0) about the target's ground (300 m), by PROJ's
    topocentric conversion (the planner uses pymap3d)."""
    lon, lat, _ = topocentric(h0=300.0).transform(east, north, 0.0, direction="INVERSE")
    return lat, lon


def _request(start: dict, **sections) -> schemas.PlanRequest:
    return schemas.PlanRequest.model_validate(
        {"payload": {"mass_kg": 0.85}, "target": TARGET, "start": start, **sections}
    )


def test_todays_request_comes_back_unchanged():
    request = schemas.PlanRequest.model_validate({"payload": {"mass_kg": 0.85}})
    assert enu_request(request).request is request


def test_a_wgs84_start_becomes_distance_heading_and_altitude():
    lat, lon = _point_at(-30.0, -40.0)  # 50 m south-west of the target
    start = {"position": {"lat_deg": lat, "lon_deg": lon, "alt_m": 325.0, "alt_datum": "amsl"}}
    converted = enu_request(_request(start)).request
    assert converted.start.distance_m == pytest.approx(50.0, abs=1e-3)
    assert converted.constraints.heading_deg == pytest.approx(
        math.degrees(math.atan2(30.0, 40.0)), abs=1e-4
    )  # from the start towards the target: north-east
    assert converted.start.altitude_m == pytest.approx(25.0, abs=1e-3)
    assert converted.start.position is None and converted.target == _request(start).target
    check_request(converted)  # the planner takes it as any ENU request


@settings(max_examples=40)
@given(st.floats(0.0, 359.9), st.floats(5.0, 900.0))
def test_any_start_point_converts_to_its_bearing_and_distance(bearing, distance):
    b = math.radians(bearing)
    lat, lon = _point_at(distance * math.sin(b), distance * math.cos(b))
    converted = enu_request(_request({"position": {"lat_deg": lat, "lon_deg": lon}})).request
    assert converted.start.distance_m == pytest.approx(distance, abs=1e-3)
    heading_gap = (converted.constraints.heading_deg - (bearing + 180.0) + 180.0) % 360.0 - 180.0
    assert abs(heading_gap) < 1e-4
    assert converted.start.altitude_m == 25.0  # no alt_m: the request's own, above the target


def test_a_bearing_from_the_target_fixes_the_opposite_heading():
    converted = enu_request(_request({"bearing_from_target_deg": 200.0, "distance_m": 60.0}))
    assert converted.request.constraints.heading_deg == pytest.approx(20.0)
    assert converted.request.start.distance_m == 60.0
    assert converted.request.start.bearing_from_target_deg is None


def test_the_targets_height_from_the_dem_names_its_datum():
    dem = read_dem(site_tiff(ridge, UTM), vertical_datum="egm96")
    request = _request({}, target={**TARGET, "alt_m": None})
    converted = enu_request(request, surface_about(dem, LAT0, LON0))
    assert converted.request.target.alt_datum == "amsl"
    assert converted.request.target.alt_m == pytest.approx(300.0 + ridge(0.0, 0.0), abs=0.05)
    assert converted.notes == ()
    egm2008 = read_dem(site_tiff(ridge, UTM), vertical_datum="egm2008")
    noted = enu_request(request, surface_about(egm2008, LAT0, LON0))
    assert noted.notes == (EGM2008_AS_EGM96,)  # no EGM2008 grid on this machine


def test_a_target_height_from_a_dem_needs_one():
    with pytest.raises(SiteError) as caught:
        enu_request(_request({}, target={**TARGET, "alt_m": None}))
    assert caught.value.loc == "target.alt_m"


def test_a_start_too_far_is_refused_naming_the_point_and_the_limit():
    lat, lon = _point_at(0.0, -1500.0)
    with pytest.raises(SiteError) as caught:
        enu_request(_request({"position": {"lat_deg": lat, "lon_deg": lon}}))
    assert caught.value.loc == "start.position" and caught.value.limit == 1000.0
    assert "start.distance_m = 1500" in caught.value.message


def test_a_start_point_and_a_heading_rule_are_refused_together():
    lat, lon = _point_at(0.0, -40.0)
    request = _request(
        {"position": {"lat_deg": lat, "lon_deg": lon}}, constraints={"heading_deg": 10.0}
    )
    with pytest.raises(SiteError) as caught:
        enu_request(request)
    assert caught.value.loc == "start.position" and "fixes the heading" in caught.value.message


@pytest.mark.parametrize(
    "start,words",
    [
        (
            {"position": {"lat_deg": 1.0, "lon_deg": 2.0}, "bearing_from_target_deg": 3.0},
            "not both",
        ),
        ({"position": {"lat_deg": 1.0, "lon_deg": 2.0}, "distance_m": 30.0}, "distance follows"),
    ],
)
def test_the_schema_takes_one_start_rule(start, words):
    with pytest.raises(ScenarioError) as caught:
        check_request({"payload": {"mass_kg": 0.85}, "target": TARGET, "start": start})
    assert caught.value.loc == "start" and words in caught.value.message


def test_a_target_height_left_to_a_dem_needs_a_dem():
    with pytest.raises(ScenarioError) as caught:
        check_request({"payload": {"mass_kg": 0.85}, "target": {**TARGET, "alt_m": None}})
    assert caught.value.loc == "target.alt_m" and "the request names none" in (caught.value.message)
