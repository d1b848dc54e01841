"""Abuse of the service's input and connections, on the real server: 4xx, never 5xx.

Each case comes from the adversarial run of issue 23: text that is not
Unicode, numbers that are not numbers, keys given twice, absurd export
intervals and deadlines, made-up methods that would grow the metrics,
connections that never send their request, foreign Host headers.
"""

from __future__ import annotations

import json
import re
import socket
import time

import httpx
import pytest
from service_harness import API_KEY, small_request

PROBLEM = "application/problem+json"
JSON = {"Content-Type": "application/json"}


def _post_raw(http: httpx.Client, body: bytes, **headers: str) -> httpx.Response:
    return http.post("/v1/plans", content=body, headers={**JSON, **headers})


@pytest.mark.parametrize(
    "body",
    [
        rb'{"payload": {"mass_kg": 0.85}, "x": "\ud800"}',
        rb'{"payload": {"mass_kg": 0.85}, "\udc00": 1}',
        rb'{"payload": {"mass_kg": 0.85, "release": {"model": "\ud800"}}}',
        rb'{"payload": {"mass_kg": 0.85}, "nodes": ["\udfff"]}',
    ],
)
def test_a_lone_surrogate_anywhere_is_422_at_the_body(http, body):
    response = _post_raw(http, body)
    assert response.status_code == 422, response.text
    assert response.headers["content-type"] == PROBLEM
    error = response.json()["errors"][0]
    assert error["loc"] == "body"
    assert "surrogate" in error["message"] and "UTF-8" in error["message"]


@pytest.mark.parametrize(
    "value,words",
    [
        ("true", "not true: booleans are not numbers"),
        ("false", "not false"),
        ('"0.85"', "not the string '0.85': drop the quotes"),
    ],
)
def test_no_bool_or_string_is_taken_as_a_number(http, value, words):
    body = f'{{"payload": {{"mass_kg": {value}}}}}'.encode()
    response = _post_raw(http, body)
    assert response.status_code == 422, response.text
    error = response.json()["errors"][0]
    assert error["loc"] == "payload.mass_kg"
    assert words in error["message"]


def test_a_fractional_node_count_is_refused(http):
    response = http.post("/v1/plans", json=small_request(nodes={"approach": 12.5}))
    assert response.status_code == 422
    error = response.json()["errors"][0]
    assert error["loc"] == "nodes.approach" and "whole number" in error["message"]


def test_a_key_given_twice_is_422_naming_it(http):
    response = _post_raw(http, b'{"payload": {"mass_kg": 0.85, "mass_kg": 1.0}}')
    assert response.status_code == 422, response.text
    error = response.json()["errors"][0]
    assert error["loc"] == "body" and "'mass_kg' appears twice" in error["message"]


def test_the_key_is_checked_before_the_body_is_read(service):
    # Malformed JSON without a key: 401, so the body was never parsed.
    response = httpx.post(service.url + "/v1/plans", content=b'{"payload": ', headers=JSON)
    assert response.status_code == 401, response.text
    with_key = httpx.post(
        service.url + "/v1/plans", content=b'{"payload": ', headers={**JSON, "X-API-Key": API_KEY}
    )
    assert with_key.status_code == 422


@pytest.mark.parametrize("dt", ["1e-308", "5e-324", "0.0009"])
def test_a_tiny_export_interval_is_422_with_the_limit(http, client, dt):
    plan = client.plan(small_request(), deadline_s=5)
    response = http.get(f"/v1/plans/{plan.id}/trajectory", params={"dt": dt})
    assert response.status_code == 422, response.text
    error = response.json()["errors"][0]
    assert error["loc"] == "dt" and error["limit"] == 0.001
    assert "at least 0.001" in error["message"]


@pytest.mark.parametrize("deadline", ["1e-300", "0.1", "0.49"])
def test_a_deadline_below_the_floor_is_422(http, deadline):
    response = http.post("/v1/plans", params={"deadline_s": deadline}, json=small_request())
    assert response.status_code == 422, response.text
    error = response.json()["errors"][0]
    assert error["loc"] == "deadline_s" and error["limit"] == 0.5


def test_a_union_parameter_error_names_the_parameter_only(http):
    response = http.get("/v1/plans", params={"since": "yesterday"})
    assert response.status_code == 422
    locs = {e["loc"] for e in response.json()["errors"]}
    assert locs == {"since"}
    assert "function" not in response.text and "constrained" not in response.text


def test_made_up_methods_add_no_metric_series(service):
    with httpx.Client(base_url=service.url) as raw:
        for i in range(40):
            raw.request(f"BREW{i}", "/healthz")
            raw.get(f"/no/such/path/{i}")
        text = raw.get("/metrics").text
    methods = set(re.findall(r'firedrop_http_requests_total\{method="([^"]+)"', text))
    assert methods <= {"GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS", "other"}
    assert "other" in methods
    routes = set(re.findall(r'route="([^"]+)"', text))
    assert not any("/no/such" in route for route in routes)


def test_a_foreign_host_header_is_refused_on_loopback(service):
    evil = httpx.get(service.url + "/v1/plans", headers={"Host": "rebind.example"})
    assert evil.status_code == 400
    assert evil.json()["type"] == "urn:firedrop:problem:host-not-allowed"
    assert "FIREDROP_ALLOWED_HOSTS" in evil.json()["detail"]
    for host in (f"localhost:{service.port}", f"127.0.0.1:{service.port}", "localhost"):
        assert httpx.get(service.url + "/healthz", headers={"Host": host}).status_code == 200


@pytest.fixture(scope="module")
def strict_clock_server(tmp_path_factory):
    from service_harness import Server

    server = Server(
        tmp_path_factory.mktemp("clock") / "data",
        env={
            "FIREDROP_HEADER_TIMEOUT_S": "1",
            "FIREDROP_BODY_TIMEOUT_S": "1",
            "FIREDROP_MAX_CONNECTIONS": "20",
            "FIREDROP_ALLOWED_HOSTS": "planner.local,127.0.0.1",
        },
    ).start()
    try:
        server.wait_healthy()
        yield server
    finally:
        server.cleanup()


def _closed_within(sock: socket.socket, seconds: float) -> float:
    """Seconds until the server closed the connection (an AssertionError if it did not)."""
    started = time.monotonic()
    sock.settimeout(seconds)
    try:
        while sock.recv(4096):
            pass
    except TimeoutError:
        raise AssertionError(f"connection still open after {seconds} s") from None
    return time.monotonic() - started


@pytest.mark.parametrize("sent", [b"", b"GET /healthz HTTP/1.1\r\nHost: planner.local\r\n"])
def test_a_connection_without_its_request_headers_is_closed(strict_clock_server, sent):
    with socket.create_connection(("127.0.0.1", strict_clock_server.port)) as sock:
        sock.sendall(sent)
        assert _closed_within(sock, 5.0) < 3.0


def test_hundreds_of_silent_connections_leave_the_service_answering(strict_clock_server):
    sockets = [
        socket.create_connection(("127.0.0.1", strict_clock_server.port)) for _ in range(300)
    ]
    try:
        time.sleep(2.5)  # Past the header timeout: every one of them is closed by now.
        answer = httpx.get(strict_clock_server.url + "/healthz", headers={"Host": "planner.local"})
        assert answer.status_code == 200
    finally:
        for sock in sockets:
            sock.close()


def test_a_body_that_stops_arriving_is_408(strict_clock_server):
    head = (
        b"POST /v1/envelope HTTP/1.1\r\nHost: planner.local\r\nContent-Type: application/json\r\n"
        b"Content-Length: 100\r\n\r\n"
    )
    with socket.create_connection(("127.0.0.1", strict_clock_server.port)) as sock:
        sock.sendall(head + b'{"payload_')
        sock.settimeout(5.0)
        answer = b""
        while chunk := sock.recv(65536):  # The answer says Connection: close.
            answer += chunk
    assert answer.startswith(b"HTTP/1.1 408"), answer[:200]
    body = json.loads(answer.split(b"\r\n\r\n", 1)[1])
    assert body["type"] == "urn:firedrop:problem:body-timeout"
    assert "FIREDROP_BODY_TIMEOUT_S" in body["detail"]


def test_configured_hosts_replace_the_loopback_names(strict_clock_server):
    url = strict_clock_server.url + "/healthz"
    assert httpx.get(url, headers={"Host": "planner.local:80"}).status_code == 200
    # localhost is a loopback name, but not one of FIREDROP_ALLOWED_HOSTS here.
    assert httpx.get(url, headers={"Host": "localhost"}).status_code == 400
