"""A plan over an uploaded DEM, end to end on the shared service: upload, plan, stored.

The ridge is the test's own function (tests/dem_files.py), so the clearance of the plan's
samples is checked against the analytic ground, not the raster the planner read.
"""

from __future__ import annotations

import httpx
import numpy as np
from dem_files import LAT0, LON0, ridge, site_tiff
from service_harness import API_KEY, small_request

H_MIN = 3.0
RASTER_TOLERANCE_M = 0.1
"""The 2.5 m raster's bilinear ground against the analytic ridge: at most a few cm."""


def test_a_plan_over_an_uploaded_ridge_clears_it_and_is_stored_with_its_site(service):
    upload = httpx.post(
        f"{service.url}/v1/terrains",
        content=site_tiff(ridge, half_m=250.0, step_m=2.5),
        params={"vertical_datum": "egm96"},
        headers={"X-API-Key": API_KEY, "Content-Type": "image/tiff"},
        timeout=60,
    )
    assert upload.status_code == 201, upload.text
    dem_id = upload.json()["id"]
    body = small_request(
        target={"lat_deg": LAT0, "lon_deg": LON0},
        constraints={"heading_deg": 0.0},
        risk={"samples": 0},
        conventional={"enabled": False},
        environment={"terrain": {"dem_id": dem_id}},
    )
    answered = service.answer(service.post_plan(body, deadline_s=10))
    assert answered.status_code in (200, 201), answered.text[:500]
    plan = answered.json()
    assert plan["status"] == "optimal"
    assert plan["site"]["dem_id"] == dem_id and plan["site"]["vertical_datum"] == "egm96"
    assert plan["site"]["plane_would_hit"] is True  # the plane's plan meets the ridge
    samples = plan["trajectory"]
    east = np.array([s["position_m"][0] for s in samples])
    north = np.array([s["position_m"][1] for s in samples])
    up = np.array([s["position_m"][2] for s in samples])
    # Heights are relative to the target's ground: the ridge's height there is the zero.
    ground = ridge(east, north) - ridge(0.0, 0.0)
    assert np.min(up - ground) >= H_MIN - RASTER_TOLERANCE_M
    # The ridge is 22 m south of the target, across the northbound run-in: it was crossed.
    assert north.min() < -32.0 and np.interp(-22.0, north, up) > ridge(0.0, -22.0) + H_MIN
    stored = httpx.get(f"{service.url}/v1/plans/{plan['id']}", timeout=30).json()
    assert stored["site"] == plan["site"] and stored["trajectory"] == plan["trajectory"]
    # A re-plan of the stored plan flies over the same DEM (the worker is handed it again).
    sample = samples[10]
    state = {k: sample[k] for k in ("position_m", "velocity_mps", "pitch_rad")}
    replanned = service.answer(
        httpx.post(
            f"{service.url}/v1/plans/{plan['id']}/replan",
            json={"state": state},
            headers={"X-API-Key": API_KEY},
            timeout=60,
        )
    )
    assert replanned.status_code in (200, 201), replanned.text[:500]
    again = replanned.json()
    assert again["status"] == "optimal" and again["replanned_from"] == plan["id"]
    assert again["site"]["dem_id"] == dem_id
    assert again["verification"]["min_clearance_m"] >= H_MIN - 0.05
