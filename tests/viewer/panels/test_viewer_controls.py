"""GUI values -> PlanRequest (viewer.panels.controls)."""

import dataclasses

import numpy as np
import pytest
from pydantic import ValidationError

import schemas
from viewer.geometry.risk import SAMPLE_FLIGHTS
from viewer.panels.controls import ControlValues, plan_request, site_offset, target_geodetic


def test_the_defaults_are_the_papers_experiment():
    # Every default of the request is the paper's; the payload (0.85 kg) is the only input,
    # and the viewer asks for the sampled flights it draws (viewer.views.risk).
    assert plan_request(ControlValues()) == schemas.PlanRequest(
        payload=schemas.Payload(mass_kg=0.85),
        risk=schemas.RiskSettings(sample_flights=SAMPLE_FLIGHTS),
    )


def test_environment_start_vehicle_and_nodes_map_one_to_one():
    values = ControlValues(
        wind_speed_mps=3.0,
        wind_from_deg=135.0,
        grade_percent=50.0,
        uphill_deg=0.0,
        payload_kg=1.1,
        start_distance_m=55.0,
        start_altitude_m=30.0,
        start_speed_mps=2.0,
        min_clearance_m=4.5,
        vehicle_mass_kg=3.5,
        max_thrust_n=60.0,
        usable_thrust_fraction=0.75,
        drag_k_kg_per_m=0.2,
        pitch_gain_per_s=5.0,
        nodes_approach=12,
        nodes_release=4,
        nodes_recovery=14,
    )
    request = plan_request(values)
    assert request.environment.wind == schemas.Wind(speed_mps=3.0, from_bearing_deg=135.0)
    assert request.environment.terrain == schemas.Terrain(
        grade_percent=50.0, uphill_bearing_deg=0.0
    )
    assert request.payload.mass_kg == 1.1
    assert request.start == schemas.Start(distance_m=55.0, altitude_m=30.0, speed_mps=2.0)
    assert request.constraints.min_clearance_m == 4.5
    assert request.vehicle == schemas.Vehicle(
        mass_kg=3.5,
        max_thrust_n=60.0,
        usable_thrust_fraction=0.75,
        drag_k_kg_per_m=0.2,
        pitch_gain_per_s=5.0,
    )
    assert request.nodes == schemas.Nodes(approach=12, release=4, recovery=14)


def test_heading_free_fixed_and_sector():
    free = plan_request(ControlValues(heading_rule="free", heading_deg=77.0))
    assert free.constraints.heading_deg is None
    assert free.constraints.heading_sector_deg is None

    fixed = plan_request(ControlValues(heading_rule="fixed", heading_deg=77.0))
    assert fixed.constraints.heading_deg == 77.0
    assert fixed.constraints.heading_sector_deg is None

    sector = plan_request(
        ControlValues(heading_rule="sector", sector_min_deg=300.0, sector_max_deg=40.0)
    )
    assert sector.constraints.heading_deg is None
    assert sector.constraints.heading_sector_deg == schemas.HeadingSector(
        min_deg=300.0, max_deg=40.0
    )


def test_a_full_turn_on_a_slider_is_north():
    request = plan_request(
        ControlValues(
            heading_rule="fixed", heading_deg=360.0, wind_from_deg=360.0, wind_speed_mps=1.0
        )
    )
    assert request.constraints.heading_deg == 0.0
    assert request.environment.wind.from_bearing_deg == 0.0


def test_release_models_and_their_parameters():
    pump = plan_request(ControlValues(release_model="pump", pump_flow_kg_per_s=1.5, aim="centroid"))
    assert pump.payload.release == schemas.PumpRelease(flow_kg_per_s=1.5, aim="centroid")
    bucket = plan_request(
        ControlValues(
            release_model="bucket",
            hole_area_m2=2e-3,
            base_area_m2=0.02,
            fluid_density_kg_per_m3=998.0,
        )
    )
    assert bucket.payload.release == schemas.BucketRelease(
        hole_area_m2=2e-3, base_area_m2=0.02, fluid_density_kg_per_m3=998.0
    )
    immediate = plan_request(ControlValues(release_model="immediate", aim="centroid"))
    assert immediate.payload.release == schemas.ImmediateRelease()


def test_impossible_inputs_are_refused_before_the_service_sees_them():
    with pytest.raises(ValidationError, match="hole_area_m2"):
        plan_request(ControlValues(release_model="bucket", hole_area_m2=0.05, base_area_m2=0.01))


def test_the_target_goes_on_wgs84_only_for_a_geodetic_site():
    assert plan_request(ControlValues(target_east_m=10.0)).target is None
    at_origin = ControlValues(geodetic=True, site_lat_deg=50.0, site_lon_deg=14.0, site_alt_m=300)
    point = target_geodetic(at_origin)
    assert (point.lat_deg, point.lon_deg, point.alt_m) == pytest.approx((50.0, 14.0, 300.0))
    # 100 m east and 50 m north on a level site: a small step east and north.
    moved = dataclasses.replace(at_origin, target_east_m=100.0, target_north_m=50.0)
    p = plan_request(moved).target
    assert p.lon_deg > 14.0 and p.lat_deg > 50.0
    # About 111 km per degree of latitude; a longitude degree shrinks by cos(lat).
    assert (p.lat_deg - 50.0) * 111_200 == pytest.approx(50.0, rel=0.01)
    assert (p.lon_deg - 14.0) * 111_320 * np.cos(np.radians(50.0)) == pytest.approx(100.0, rel=0.01)
    # Typing the target's lat/lon back gives the same site offset.
    assert site_offset(moved, p.lat_deg, p.lon_deg) == pytest.approx((100.0, 50.0), abs=0.01)


def test_a_target_up_the_slope_is_higher():
    site = ControlValues(geodetic=True, grade_percent=20.0, uphill_deg=0.0, site_alt_m=100.0)
    up = target_geodetic(dataclasses.replace(site, target_north_m=50.0))
    assert up.alt_m == pytest.approx(100.0 + 0.2 * 50.0, abs=0.01)


def test_the_safety_modes_map_to_the_request():
    plain = plan_request(ControlValues())
    assert plain.safety.failsafe == "none"
    assert plain.safety.max_ground_contact_probability is None
    assert plain.fire_zone.radius_m is None  # the service's default radius, from the footprint
    # An unticked bound sends no bound, whatever value its box holds.
    assert (
        plan_request(
            ControlValues(max_ground_contact_probability=0.2)
        ).safety.max_ground_contact_probability
        is None
    )
    safe = plan_request(
        ControlValues(
            failsafe=True,
            risk_bounded=True,
            max_ground_contact_probability=2e-3,
            risk_confidence=0.9,
            fire_radius_auto=False,
            fire_radius_m=8.0,
            plume_height_m=20.0,
            keep_out=True,
        )
    )
    assert safe.safety == schemas.Safety(
        failsafe="stuck_payload", max_ground_contact_probability=2e-3, confidence=0.9
    )
    assert safe.fire_zone == schemas.FireZone(radius_m=8.0, plume_height_m=20.0, keep_out=True)
