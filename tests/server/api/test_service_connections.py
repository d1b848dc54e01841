"""Connections against a real server: the cap within the descriptor limit, the probes
answered past it, request smuggling and oversized headers refused as problems.

Before: with 300 idle connections ``/healthz`` and ``POST /v1/plans`` got a bare
text/plain 503 without Retry-After; under ``ulimit -n 256`` the default cap of 256 let
the service run out of descriptors (``/healthz`` timed out, the log filled with
``accept()`` tracebacks); Content-Length with Transfer-Encoding got no answer at all and
a 64 KB header was taken.
"""

from __future__ import annotations

import json
import socket
import time

import httpx
import pytest
from service_harness import API_KEY, Server, small_request

PROBLEM = "application/problem+json"


def _exchange(port: int, request: bytes, timeout_s: float = 10.0) -> tuple[int, dict, float]:
    """Send raw bytes, read the answer until the server closes: (status, problem, seconds)."""
    started = time.monotonic()
    with socket.create_connection(("127.0.0.1", port)) as sock:
        sock.settimeout(timeout_s)
        sock.sendall(request)
        answer = b""
        while chunk := sock.recv(65536):
            answer += chunk
    head, _, body = answer.partition(b"\r\n\r\n")
    assert b"content-type: application/problem+json" in head.lower(), head
    return int(head.split()[1]), json.loads(body), time.monotonic() - started


def test_content_length_with_transfer_encoding_is_400_at_once(service):
    request = (
        b"POST /v1/plans HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
        b"Content-Length: 5\r\nTransfer-Encoding: chunked\r\n\r\n"
        b"0\r\n\r\n"
    )
    status, problem, seconds = _exchange(service.port, request)
    assert status == 400, problem
    assert "Content-Length and Transfer-Encoding" in problem["detail"]
    assert seconds < 5.0  # answered, not left to wait for a body


@pytest.mark.parametrize("pieces", [1, 16])
def test_an_oversized_header_is_431(service, pieces):
    head = b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Big: " + b"a" * 65536 + b"\r\n\r\n"
    step = len(head) // pieces + 1
    with socket.create_connection(("127.0.0.1", service.port)) as sock:
        sock.settimeout(10.0)
        for start in range(0, len(head), step):
            try:
                sock.sendall(head[start : start + step])
            except OSError:
                break  # Refused before all of it was sent.
        answer = b""
        try:
            while chunk := sock.recv(65536):
                answer += chunk
        except ConnectionResetError:
            pass
    head_out, _, body = answer.partition(b"\r\n\r\n")
    assert head_out.startswith(b"HTTP/1.1 431"), answer[:300]
    assert "FIREDROP_MAX_HEADER_BYTES" in json.loads(body)["detail"]


@pytest.fixture(scope="module")
def few_descriptors(tmp_path_factory):
    """A server under ``ulimit -n 256`` with the default FIREDROP_MAX_CONNECTIONS (256)."""
    server = Server(
        tmp_path_factory.mktemp("nofile") / "data",
        env={"FIREDROP_API_KEYS": API_KEY, "FIREDROP_HEADER_TIMEOUT_S": "120"},
        prefix=["prlimit", "--nofile=256:256", "--"],
    ).start()
    try:
        server.wait_ready()
        yield server
    finally:
        server.cleanup()


def _hold(port: int, count: int) -> list[socket.socket]:
    return [socket.create_connection(("127.0.0.1", port)) for _ in range(count)]


def test_past_the_cap_probes_are_answered_and_the_rest_is_503(few_descriptors):
    held = _hold(few_descriptors.port, 300)
    try:
        time.sleep(1.0)
        for path in ("/healthz", "/readyz"):
            assert httpx.get(few_descriptors.url + path, timeout=30).status_code == 200, path
        answer = httpx.post(
            few_descriptors.url + "/v1/plans",
            json=small_request(),
            headers={"X-API-Key": API_KEY},
            timeout=30,
        )
        assert answer.status_code == 503, answer.text
        assert answer.headers["content-type"] == PROBLEM
        assert answer.headers["retry-after"] == "1"
        assert "FIREDROP_MAX_CONNECTIONS" in answer.json()["detail"]
    finally:
        for sock in held:
            sock.close()
    log = few_descriptors.log()
    assert "serving at most" in log and "ulimit -n" in log


def test_more_connections_than_descriptors_leave_it_answering_and_the_log_short(
    few_descriptors,
):
    before = few_descriptors.log().count("\n")
    held = _hold(few_descriptors.port, 500)
    try:
        time.sleep(2.0)
        assert httpx.get(few_descriptors.url + "/healthz", timeout=30).status_code == 200
    finally:
        for sock in held:
            sock.close()
    time.sleep(1.0)
    # The oldest idle connections made room; whatever was refused is a few warnings.
    assert httpx.get(few_descriptors.url + "/healthz", timeout=30).status_code == 200
    log = few_descriptors.log()
    assert log.count("\n") - before < 20, log[-3000:]
    assert "Traceback" not in log
