"""Exposure and the conventional drop over REST: real server, real planner, real HTTP."""

from __future__ import annotations

import pytest
from service_harness import small_request

from schemas import Plan


def test_a_plan_carries_its_exposure_and_the_conventional_drop(http):
    request = small_request(constraints={"heading_deg": 0.0}, risk={"samples": 50})
    response = http.post("/v1/plans", params={"deadline_s": 10}, json=request)
    assert response.status_code == 201, response.text
    plan = Plan.model_validate(response.json())
    assert plan.status == "optimal", plan.reason
    assert plan.request.fire_zone.radius_m is None  # the default, reported in the exposure
    assert plan.exposure is not None and plan.exposure.radius_m == pytest.approx(5.0)
    assert plan.exposure.plume_height_m == pytest.approx(15.0)
    conventional = plan.conventional
    assert conventional is not None and conventional.status == "optimal", conventional.reason
    v_nd = plan.envelope.loaded.v_nd_mps
    assert conventional.release is not None and conventional.release.speed_mps <= v_nd * 1.002
    assert conventional.peak_speed_mps is not None and conventional.peak_speed_mps <= v_nd * 1.002
    assert conventional.risk is not None  # its own dispersion, with the request's settings
    assert conventional.trajectory and conventional.trajectory[1].t_s == pytest.approx(plan.dt_s)
    assert conventional.exposure is not None
    assert plan.exposure_ratio == pytest.approx(
        conventional.exposure.time_in_zone_s / plan.exposure.time_in_zone_s
    )


def test_the_zone_and_the_conventional_drop_as_asked(http):
    request = small_request(
        constraints={"heading_deg": 0.0},
        risk={"samples": 0},
        fire_zone={"radius_m": 8.0, "plume_height_m": 10.0},
        conventional={"trajectory": False},
    )
    plan = Plan.model_validate(
        http.post("/v1/plans", params={"deadline_s": 10}, json=request).json()
    )
    assert plan.exposure is not None and plan.exposure.radius_m == 8.0
    assert plan.conventional is not None and plan.conventional.trajectory is None
    assert plan.conventional.risk is None
    off = small_request(conventional={"enabled": False}, risk={"samples": 0})
    body = http.post("/v1/plans", params={"deadline_s": 10}, json=off).json()
    assert body["conventional"] is None and body["exposure"] is not None


@pytest.mark.parametrize(
    ("fire_zone", "loc", "value"),
    [
        ({"radius_m": 0.0}, "radius_m", 0.0),
        ({"radius_m": -3.0}, "radius_m", -3.0),
        ({"plume_height_m": 5000.0}, "plume_height_m", 5000.0),
        ({"keep_out": "yes"}, "keep_out", "yes"),
        ({"depth_m": 3.0}, "depth_m", 3.0),
    ],
)
def test_a_bad_fire_zone_is_a_422_naming_the_field(http, fire_zone, loc, value):
    response = http.post("/v1/plans", json=small_request(fire_zone=fire_zone))
    assert response.status_code == 422, response.text
    errors = response.json()["errors"]
    assert any(e["loc"] == f"fire_zone.{loc}" and e["value"] == value for e in errors), errors
