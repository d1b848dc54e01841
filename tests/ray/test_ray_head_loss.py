"""The Ray head dies under a running service: ``/readyz`` and new plans say so (503 naming
it), and the service restarts its local Ray and plans again, well past the time after
which Ray's driver would have ended the process.

That time is Ray's ``gcs_rpc_server_reconnect_timeout_s`` (60 s by default: "Failed to
connect to GCS within 60 seconds ... The program will terminate"); the service's
environment sets it to :data:`DRIVER_GIVES_UP_S` through ``RAY_gcs_rpc_server_reconnect_timeout_s``
(Ray reads ``RAY_<config>`` at ``ray.init``), so the test waits seconds past it, not a
minute. The service sees the loss in about 2 s (``server.pool.ray_head``): well inside it.

The service starts its own local Ray (``FIREDROP_POOL=ray`` without an address), so the
head killed is this test's alone: its ``gcs_server`` is found in the service's session.
"""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import httpx
import pytest
from service_harness import API_KEY, small_request

pytestmark = pytest.mark.slow

DRIVER_GIVES_UP_S = 12

ENV = {
    "RAY_gcs_rpc_server_reconnect_timeout_s": str(DRIVER_GIVES_UP_S),
    "FIREDROP_POOL": "ray",
    "FIREDROP_WORKERS": "1",
    "FIREDROP_API_KEYS": API_KEY,
    "FIREDROP_MAX_NODES_TOTAL": "120",
    "RAY_USAGE_STATS_ENABLED": "0",
}


def _in_session(sid: int, name: str) -> list[int]:
    """PIDs of the processes of session ``sid`` whose command line holds ``name``."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            if os.getsid(int(entry.name)) != sid:
                continue
            command = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if name in command:
            found.append(int(entry.name))
    return found


def _readiness(url: str) -> httpx.Response:
    return httpx.get(f"{url}/readyz", timeout=10)


def test_a_lost_ray_head_is_said_refused_by_name_and_recovered(make_server):
    server = make_server("ray-head", env=ENV).start()
    server.wait_ready()
    assert server.post_plan(small_request()).status_code == 201
    (gcs,) = _in_session(server.process.pid, "gcs_server")
    os.kill(gcs, signal.SIGKILL)
    lost_at = time.monotonic()

    while (ready := _readiness(server.url)).status_code == 200:
        assert time.monotonic() - lost_at < 20, "readyz still 200 after the head died"
        time.sleep(0.2)
    detail = ready.json()["readiness"]["detail"]
    assert "Ray head" in detail and "stopped answering" in detail, detail
    refused = server.post_plan(small_request(), timeout_s=60)
    assert refused.status_code == 503, refused.text
    assert refused.json()["type"].endswith("pool-unavailable") and "Ray head" in refused.text
    assert refused.headers["retry-after"]

    while _readiness(server.url).status_code != 200:
        assert server.process.poll() is None, "the service ended"
        assert time.monotonic() - lost_at < 300, "no recovery from the lost head"
        time.sleep(1)
    planned = server.answer(server.post_plan(small_request()))
    assert planned.status_code in (200, 201), planned.text
    # Past the time after which Ray's old driver would have ended the process.
    time.sleep(max(0.0, DRIVER_GIVES_UP_S + 8 - (time.monotonic() - lost_at)))
    assert server.process.poll() is None and _readiness(server.url).status_code == 200
    assert "Traceback" not in server.log()
