"""Bad input: every case in the table is a 422 problem naming the field, never a 5xx."""

from __future__ import annotations

import copy

import pytest
from service_harness import small_request

PROBLEM = "application/problem+json"


def _with(path: str, value) -> dict:
    """A small valid request with one field (dotted path) set to ``value``."""
    request = copy.deepcopy(small_request())
    node = request
    *parents, leaf = path.split(".")
    for key in parents:
        node = node.setdefault(key, {})
    node[leaf] = value
    return request


def _without(path: str) -> dict:
    request = copy.deepcopy(small_request())
    *parents, leaf = path.split(".")
    node = request
    for key in parents:
        node = node[key]
    del node[leaf]
    return request


# (case, request body, field the answer must name)
CASES = [
    ("payload missing", _without("payload"), "payload"),
    ("mass missing", _without("payload.mass_kg"), "payload.mass_kg"),
    ("negative mass", _with("payload.mass_kg", -1.0), "payload.mass_kg"),
    ("zero mass", _with("payload.mass_kg", 0.0), "payload.mass_kg"),
    ("mass as text", _with("payload.mass_kg", "heavy"), "payload.mass_kg"),
    ("mass as list", _with("payload.mass_kg", [1, 2]), "payload.mass_kg"),
    ("vehicle mass zero", _with("vehicle.mass_kg", 0), "vehicle.mass_kg"),
    ("no thrust", _with("vehicle.max_thrust_n", 0), "vehicle.max_thrust_n"),
    (
        "usable fraction above 1",
        _with("vehicle.usable_thrust_fraction", 1.5),
        "vehicle.usable_thrust_fraction",
    ),
    ("hurricane", _with("environment.wind.speed_mps", 100.0), "environment.wind.speed_mps"),
    (
        "bearing 400",
        _with("environment.wind.from_bearing_deg", 400.0),
        "environment.wind.from_bearing_deg",
    ),
    (
        "negative grade",
        _with("environment.terrain.grade_percent", -5),
        "environment.terrain.grade_percent",
    ),
    ("unknown top-level field", _with("colour", "red"), "colour"),
    ("unknown nested field", _with("vehicle.colour", "red"), "vehicle.colour"),
    ("misspelt field", _with("start.altitude", 30), "start.altitude"),
    ("unknown release model", _with("payload.release", {"model": "sprinkler"}), "payload.release"),
    ("release without model", _with("payload.release", {"flow_kg_per_s": 2.0}), "payload.release"),
    (
        "negative pump flow",
        _with("payload.release", {"model": "pump", "flow_kg_per_s": -2}),
        "payload.release.flow_kg_per_s",
    ),
    (
        "bucket hole as big as the base",
        _with("payload.release", {"model": "bucket", "hole_area_m2": 0.02, "base_area_m2": 0.01}),
        "payload.release",
    ),
    ("huge node count", _with("nodes.approach", 100_000), "nodes.approach"),
    ("fractional nodes", _with("nodes.recovery", 12.5), "nodes.recovery"),
    ("too few nodes", _with("nodes.approach", 1), "nodes.approach"),
    (
        "total nodes above the service limit",
        _with("nodes", {"approach": 100, "release": 4, "recovery": 100}),
        "nodes",
    ),
    (
        "heading and sector",
        _with(
            "constraints",
            {"heading_deg": 10.0, "heading_sector_deg": {"min_deg": 0, "max_deg": 90}},
        ),
        "constraints",
    ),
    ("bad target latitude", _with("target", {"lat_deg": 91.0, "lon_deg": 0.0}), "target.lat_deg"),
    ("T/W below 1 with the payload", _with("payload.mass_kg", 2.5), "payload.mass_kg"),
    (
        "start below the clearance",
        _with("start", {"distance_m": 40.0, "altitude_m": 2.0}),
        "start.altitude_m",
    ),
    ("body is a list", [1, 2, 3], "body"),
]


@pytest.mark.parametrize(
    "body,loc", [(b, loc) for _, b, loc in CASES], ids=[name for name, _, _ in CASES]
)
def test_bad_request_is_422_naming_the_field(http, body, loc):
    response = http.post("/v1/plans", json=body)
    assert response.status_code == 422, response.text
    assert response.headers["content-type"] == PROBLEM
    problem = response.json()
    assert problem["status"] == 422 and problem["title"] and problem["detail"]
    locs = [e["loc"] for e in problem["errors"]]
    assert loc in locs, locs
    assert all(e["message"] for e in problem["errors"])
    assert "Traceback" not in response.text


# NaN and infinity are not JSON, but Python's and JavaScript's encoders write them.
@pytest.mark.parametrize("literal", ["NaN", "Infinity", "-Infinity"])
def test_non_finite_numbers_are_422(http, literal):
    body = '{"payload": {"mass_kg": LITERAL}, "nodes": {"approach": 12, "recovery": 12}}'
    body = body.replace("LITERAL", literal)
    response = http.post("/v1/plans", content=body, headers={"Content-Type": "application/json"})
    assert response.status_code == 422, response.text
    error = response.json()["errors"][0]
    assert error["loc"] == "payload.mass_kg"
    assert "finite" in error["message"]
    assert error["value"] in ("nan", "inf", "-inf")


def test_malformed_json_is_422_at_the_body(http):
    response = http.post(
        "/v1/plans", content=b'{"payload": ', headers={"Content-Type": "application/json"}
    )
    assert response.status_code == 422
    assert response.json()["errors"][0]["loc"] == "body"


def test_empty_body_is_422(http):
    response = http.post("/v1/plans", content=b"", headers={"Content-Type": "application/json"})
    assert response.status_code == 422
    assert response.json()["errors"][0]["loc"] == "body"


@pytest.mark.parametrize(
    "params,loc",
    [
        ({"deadline_s": 0}, "deadline_s"),
        ({"deadline_s": -1}, "deadline_s"),
        ({"deadline_s": 1000}, "deadline_s"),
        ({"deadline_s": "soon"}, "deadline_s"),
        ({"wait": "maybe"}, "wait"),
    ],
)
def test_bad_query_parameters_are_422(http, params, loc):
    response = http.post("/v1/plans", params=params, json=small_request())
    assert response.status_code == 422, response.text
    assert response.json()["errors"][0]["loc"] == loc


def test_the_limit_is_reported(http):
    response = http.post("/v1/plans", json=_with("payload.mass_kg", -1.0))
    error = response.json()["errors"][0]
    assert error["value"] == -1.0 and error["limit"] == 0.001
    assert "at least 0.001" in error["message"]


def test_thrust_to_weight_message_is_in_operator_terms(http):
    response = http.post("/v1/plans", json=_with("payload.mass_kg", 2.5))
    error = response.json()["errors"][0]
    assert "T/W" in error["message"]


@pytest.mark.parametrize(
    "state,loc",
    [
        ({"position_m": [0, 1], "velocity_mps": [0, 0, 0], "pitch_rad": 0}, "state.position_m"),
        ({"position_m": [0, 1, 2], "velocity_mps": [0, 0, 0], "pitch_rad": 3.0}, "state.pitch_rad"),
        ({"position_m": [0, 1, 2], "velocity_mps": [0, 0, 0]}, "state.pitch_rad"),
    ],
)
def test_bad_replan_state_is_422(http, client, state, loc):
    plan = client.plan(small_request(), deadline_s=5)
    response = http.post(f"/v1/plans/{plan.id}/replan", json={"state": state})
    assert response.status_code == 422, response.text
    assert loc in [e["loc"] for e in response.json()["errors"]]


def test_bad_envelope_request_is_422(http):
    response = http.post("/v1/envelope", json={"payload_mass_kg": -3})
    assert response.status_code == 422
    assert response.json()["errors"][0]["loc"] == "payload_mass_kg"
