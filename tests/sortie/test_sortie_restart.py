"""A sortie of several drops survives a kill -9 of its service half way: restarted on the
same data directory, the service takes the sortie up at once (SQLite: one service per data
directory, so a claim of another replica id is a dead process's), and the sortie finishes
with every drop planned once, under the ids it was accepted with."""

from __future__ import annotations

import time

import httpx
import pytest
from service_harness import API_KEY
from sortie_cases import fire_line_request, lonlat

pytestmark = pytest.mark.slow

KEY = {"X-API-Key": API_KEY}
ENV = {
    "FIREDROP_API_KEYS": API_KEY,
    "FIREDROP_WORKERS": "1",
    "FIREDROP_MAX_NODES_TOTAL": "120",
    "FIREDROP_LOG_LEVEL": "info",
    # Longer than the test waits: the restart must not wait out the dead process's lease.
    "FIREDROP_JOB_LEASE_S": "600",
}


def _poll(url: str, until: float) -> httpx.Response:
    while True:
        answer = httpx.get(url, timeout=30)
        if answer.status_code != 202 or time.monotonic() > until:
            return answer
        time.sleep(0.2)


def test_a_sortie_killed_half_way_finishes_after_the_restart_with_each_drop_planned_once(
    make_server,
):
    server = make_server("sortie-restart", env=ENV).start()
    server.wait_ready()
    line = {"type": "LineString", "coordinates": [lonlat(0, 0), lonlat(299.5, 0)]}
    body = fire_line_request(fire_line=line, spacing_m=60.0)
    answer = httpx.post(
        f"{server.url}/v1/sorties", json=body, params={"deadline_s": 8}, headers=KEY, timeout=60
    )
    assert answer.status_code == 202, answer.text
    total = answer.json()["drops_total"]
    assert total >= 5
    url = f"{server.url}{answer.headers['Location']}"
    give_up = time.monotonic() + 120
    while (done := httpx.get(url, timeout=30).json().get("drops_done", 0)) < 2:
        assert time.monotonic() < give_up, "no drop was planned in time"
        time.sleep(0.1)
    assert done < total, "the sortie finished before it could be killed half way"
    server.kill()

    server.start()
    server.wait_healthy()
    finished = _poll(url, time.monotonic() + 180)
    assert finished.status_code == 200, finished.text
    sortie = finished.json()
    ids = [drop["plan_id"] for drop in sortie["drops"]]
    assert len(ids) == total == len(set(ids))
    assert all(drop["status"] == "optimal" for drop in sortie["drops"]), sortie["drops"]
    plans = httpx.get(f"{server.url}/v1/plans", params={"limit": 500}, timeout=30).json()
    assert sorted(p["id"] for p in plans["items"]) == sorted(ids)  # each planned once
    assert "Traceback" not in server.log()
