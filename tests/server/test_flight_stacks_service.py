"""The flight-stack exports through a real ``firedrop serve``: formats, defaults, limits, refusals.

One small plan (SMALL_NODES, a geodetic target) is solved by the shared
server; every format is fetched over HTTP, compared with the pure export of
the plan the server answered, and read back by csv, json or pymavlink.
"""

from __future__ import annotations

import csv
import io
import json
import time

import httpx
import pytest
from service_harness import API_KEY, small_request

from flight.exports import export
from flight.samples import resample
from flight.stacks.limits import flight_stack_limits

TARGET = {"lat_deg": 49.2, "lon_deg": 16.6, "alt_m": 310.0}

NEW_FORMATS = {
    "px4_setpoints": ("text/csv", "setpoints-{id}-px4.csv"),
    "ardupilot_guided": ("text/csv", "setpoints-{id}-ardupilot.csv"),
    "px4_params": ("text/plain", "limits-{id}-px4.params"),
    "ardupilot_params": ("text/plain", "limits-{id}-ardupilot.parm"),
    "mrs_meta": ("application/json", "trajectory-{id}-mrs.json"),
    "ardupilot_waypoints": ("text/plain", "plan-{id}-fallback-untimed-amsl.waypoints"),
}


@pytest.fixture(scope="module")
def stored(service) -> dict:
    """The plan as the store answers it (GET), solved with a target."""
    headers = {"X-API-Key": API_KEY}
    response = httpx.post(
        f"{service.url}/v1/plans", json=small_request(target=TARGET), headers=headers, timeout=60
    )
    # 202: the plan outlived the synchronous wait (a busy machine); it is polled until stored.
    assert response.status_code in (201, 202), response.text
    url = f"{service.url}/v1/plans/{response.json()['id']}"
    deadline = time.monotonic() + 120
    while (got := httpx.get(url, timeout=30)).status_code == 202 and time.monotonic() < deadline:
        time.sleep(0.5)
    assert got.status_code == 200, got.text
    return got.json()


def _get(http: httpx.Client, plan: dict, **params) -> httpx.Response:
    return http.get(f"/v1/plans/{plan['id']}/trajectory", params=params)


@pytest.mark.parametrize("fmt", sorted(NEW_FORMATS))
def test_every_flight_stack_format_over_http(http, stored, fmt):
    media, name = NEW_FORMATS[fmt]
    response = _get(http, stored, format=fmt, dt=0.1)
    assert response.status_code == 200, response.text
    assert response.headers["content-type"].startswith(media)
    assert name.format(id=stored["id"]) in response.headers["content-disposition"]
    assert response.text == export(stored, fmt, 0.1)


def test_setpoints_over_http_read_back(http, stored):
    release = stored["release"]["time_s"]
    px4 = list(csv.DictReader(io.StringIO(_get(http, stored, format="px4_setpoints").text)))
    events = [r for r in px4 if r["event"] == "release"]
    first_us = int(px4[0]["timestamp_us"])  # TrajectorySetpoint.timestamp: microseconds
    at = (int(events[0]["timestamp_us"]) - first_us) * 1e-6 + stored["trajectory"][0]["t_s"]
    assert len(events) == 1 and at == pytest.approx(release, abs=1e-6)
    assert float(px4[0]["z_m"]) < 0  # NED: above the target is negative down.
    guided = list(csv.DictReader(io.StringIO(_get(http, stored, format="ardupilot_guided").text)))
    assert {r["coordinate_frame"] for r in guided} == {"1"}  # MAV_FRAME_LOCAL_NED.
    assert float(guided[0]["time_boot_ms"]) == 0.0
    # Both at the default dt, 0.02 s: one row per 20 ms plus the event rows.
    grid = [float(r["time_boot_ms"]) for r in guided if not r["event"]]
    assert grid[1] - grid[0] == pytest.approx(20.0, abs=1e-3)


def test_parameter_files_over_http_set_what_the_limits_say(http, stored):
    limits = stored["flight_stack_limits"]
    params = _get(http, stored, format="px4_params").text.splitlines()
    body = [line.split("\t") for line in params if line and not line.startswith("#")]
    short = {r["name"] for r in limits["px4"]["parameters"] if not r["default_suffices"]}
    assert {row[2] for row in body} == short
    parm = _get(http, stored, format="ardupilot_params").text.splitlines()
    names = {line.split(",")[0] for line in parm if line and not line.startswith("#")}
    assert names == {
        r["name"] for r in limits["ardupilot"]["parameters"] if not r["default_suffices"]
    }


def test_mrs_defaults_to_the_loaders_dt_over_http(http, stored):
    lines = _get(http, stored, format="mrs").text.splitlines()
    assert len(lines) == len(resample(stored, 0.2, tail="extrapolate"))
    assert len(lines) != len(resample(stored, 0.02, tail="extrapolate"))
    meta = json.loads(_get(http, stored, format="mrs_meta").text)
    assert meta["dt_s"] == 0.2 and meta["samples"] == len(lines)
    assert meta["events"][0]["event"] == "release"
    assert meta["events"][0]["time_s"] == pytest.approx(stored["release"]["time_s"], abs=1e-6)
    # The other formats keep 0.02 s.
    rows = list(csv.DictReader(io.StringIO(_get(http, stored, format="csv").text)))
    grid = [float(r["t_s"]) for r in rows if not r["event"]]
    assert grid[1] - grid[0] == pytest.approx(0.02, abs=1e-6)


def test_a_stored_plan_carries_its_flight_stack_limits(stored):
    limits = stored["flight_stack_limits"]
    assert limits is not None
    assert limits["px4"]["release"] == "PX4 v1.15"
    assert limits["ardupilot"]["release"].startswith("ArduPilot Copter")
    names = {r["name"] for r in limits["px4"]["parameters"]}
    assert {"MPC_TILTMAX_AIR", "MPC_Z_VEL_MAX_DN", "MPC_XY_VEL_MAX"} <= names
    assert "ANGLE_MAX" in {r["name"] for r in limits["ardupilot"]["parameters"]}
    # The server's figures are the pure function's of the plan's own trajectory.
    local = flight_stack_limits(stored)
    assert local is not None
    assert limits["needed"] == pytest.approx(local["needed"], rel=1e-6)


def test_qgc_over_http_vehicle_and_heights(http, stored):
    default = _get(http, stored, format="qgc")
    assert default.status_code == 200
    # The geoid is installed (make test): AMSL heights by default, and the name says so.
    assert "fallback-untimed-amsl" in default.headers["content-disposition"]
    assert {i["frame"] for i in default.json()["mission"]["items"]} == {0, 2}
    relative = _get(http, stored, format="qgc", heights="relative")
    assert "fallback-untimed-relalt" in relative.headers["content-disposition"]
    document = relative.json()
    assert document["mission"]["vehicleType"] == 13  # MAV_TYPE_HEXAROTOR.
    assert {i["frame"] for i in document["mission"]["items"]} == {2, 3}
    quad = _get(http, stored, format="qgc", vehicle="quadrotor", heights="relative").json()
    assert quad["mission"]["vehicleType"] == 2
    assert quad["mission"]["items"] == document["mission"]["items"]


@pytest.mark.parametrize(
    "params,loc,value,allowed",
    [
        ({"format": "kml"}, "format", "kml", "px4_setpoints"),
        ({"format": "px4_setpoints", "dt": 0}, "dt", 0, "0.001"),
        ({"format": "mrs", "dt": 60}, "dt", 60, "10"),
        ({"format": "mrs_meta", "dt": "fast"}, "dt", "fast", "number"),
        ({"format": "qgc", "vehicle": "blimp"}, "vehicle", "blimp", "hexarotor"),
        ({"format": "qgc", "heights": "agl"}, "heights", "agl", "relative"),
        ({"format": "ardupilot_waypoints", "takeoff": "maybe"}, "takeoff", "maybe", "bool"),
    ],
)
def test_bad_values_are_422_naming_parameter_value_and_whats_allowed(
    http, stored, params, loc, value, allowed
):
    response = _get(http, stored, **params)
    assert response.status_code == 422, response.text
    assert response.headers["content-type"] == "application/problem+json"
    problem = response.json()
    error = problem["errors"][0]
    assert error["loc"] == loc
    assert str(error["value"]) == str(value)  # A query value is text.
    assert allowed in error["message"] + json.dumps(error.get("limit"))
    assert loc in problem["detail"]
