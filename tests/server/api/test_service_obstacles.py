"""Obstacles through the real service: one at the target is a 422 naming the feature,
with nothing stored; a plan past a shed names it in the stored plan."""

from __future__ import annotations

import numpy as np
from dem_files import LAT0, LON0
from service_harness import small_request

from planner.terrain.coordinates import Origin, geodetic_of

ORIGIN = Origin(LAT0, LON0, 0.0)


def _square(east: float, north: float, half: float) -> list[list[float]]:
    e = np.array([-1, 1, 1, -1, -1]) * half + east
    n = np.array([-1, -1, 1, 1, -1]) * half + north
    lat, lon, _ = geodetic_of(ORIGIN, e, n, 0.0 * e)
    return [[float(a), float(b)] for a, b in zip(lon, lat, strict=True)]


def _request(*squares) -> dict:
    features = [
        {
            "type": "Feature",
            "geometry": {"type": "Polygon", "coordinates": [_square(*square)]},
            "properties": {"kind": "obstacle", "height_m": 8.0, "name": f"shed {i}"},
        }
        for i, square in enumerate(squares)
    ]
    return small_request(
        target={"lat_deg": LAT0, "lon_deg": LON0},
        constraints={"heading_deg": 0.0},
        environment={"obstacles": {"type": "FeatureCollection", "features": features}},
        risk={"samples": 0},
        conventional={"enabled": False},
    )


def test_an_obstacle_at_the_target_is_422_with_nothing_stored(http):
    before = http.get("/v1/plans", params={"limit": 100}).json()["items"]
    response = http.post("/v1/plans", json=_request((200.0, 200.0, 5.0), (1.0, 0.0, 2.0)))
    assert response.status_code == 422, response.text
    (error,) = response.json()["errors"]
    assert error["loc"] == "environment.obstacles.features.1"
    assert "shed 1 is at the target" in error["message"]
    after = http.get("/v1/plans", params={"limit": 100}).json()["items"]
    assert [p["id"] for p in after] == [p["id"] for p in before]


def test_a_plan_past_a_shed_names_it_in_the_stored_plan(client):
    # A shed 8 m tall 25 m before the target, across the northbound approach.
    plan = client.plan(_request((0.0, -25.0, 4.0)), deadline_s=10)
    assert plan.status == "optimal", plan.reason
    (shed,) = client.get_plan(plan.id).obstacles
    assert shed.name == "shed 0" and shed.kind == "obstacle" and shed.margin_m == 2.0
    assert shed.least_clearance_m >= 2.0 - 0.05
