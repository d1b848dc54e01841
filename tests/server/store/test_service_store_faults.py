"""A full disk and a read-only store: clear 503/507 problems, no corruption, nothing lost.

As root the disk is a real 3 MB tmpfs mounted in the server's own mount
namespace. The read-only store is a chmod'ed directory, with root's
override of file modes dropped (setpriv) so the permissions bite. (A file
system cannot be remounted read-only under a running store: Linux refuses
while files are open for writing.)
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import sqlite3
import subprocess
import sys
from datetime import datetime
from pathlib import Path

import httpx
import pytest
from service_harness import API_KEY, small_request

from server.store import PlanRecord, SqlitePlanStore

ROOT = os.geteuid() == 0
HEADERS = {"X-API-Key": API_KEY}
NO_OVERRIDE = ["setpriv", "--bounding-set", "-dac_override,-dac_read_search,-fowner"]


def _post(url: str) -> httpx.Response:
    return httpx.post(url + "/v1/plans", json=small_request(), headers=HEADERS, timeout=120)


def _integrity(path: Path, namespace_of: int | None = None) -> str:
    """SQLite's integrity check of the file, seen from the server's mount namespace if given."""
    if namespace_of is None:
        with sqlite3.connect(f"file:{path}?mode=ro", uri=True) as db:
            return db.execute("PRAGMA integrity_check").fetchone()[0]
    script = (
        "import sqlite3, sys; db = sqlite3.connect(sys.argv[1]); "
        "print(db.execute('PRAGMA integrity_check').fetchone()[0])"
    )
    result = subprocess.run(
        ["nsenter", "-t", str(namespace_of), "-m", sys.executable, "-c", script, str(path)],
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
    return result.stdout.strip()


@pytest.mark.skipif(not ROOT or not shutil.which("unshare"), reason="needs root for a tmpfs")
def test_full_disk_is_507_and_loses_nothing(make_server, tmp_path):
    data = tmp_path / "tmpfs"
    data.mkdir()
    mount = 'mount -t tmpfs -o size=3m firedrop-test "$0" && exec "$@"'
    server = make_server(
        "tmpfs",
        env={"FIREDROP_API_KEYS": API_KEY},
        prefix=["unshare", "-m", "--propagation", "private", "sh", "-c", mount, str(data)],
    ).start()
    server.wait_ready()
    pid = server.process.pid

    kept = {}
    # Fill the disk.
    full = None
    for _ in range(80):
        answer = _post(server.url)
        if answer.status_code == 201:
            kept[answer.json()["id"]] = answer.json()
            continue
        full = answer
        break
    assert full is not None, "3 MB should not hold 80 plans"
    assert full.status_code == 507, full.text
    problem = full.json()
    assert problem["type"] == "urn:firedrop:problem:store-full"
    assert "full" in problem["detail"] and "no stored plan was lost" in problem["detail"]
    readiness = httpx.get(server.url + "/readyz").json()["readiness"]
    assert readiness["store"] == "full"

    # Every plan answered with 201 is still there, unchanged, and the file is sound.
    for plan_id, plan in kept.items():
        assert httpx.get(f"{server.url}/v1/plans/{plan_id}").json() == plan
    assert _integrity(data / "plans.sqlite3", namespace_of=pid) == "ok"
    listed = httpx.get(server.url + "/v1/plans", params={"limit": 500}).json()["items"]
    assert {p["id"] for p in listed} == set(kept)


def _seed_store(directory: Path, plans: list[dict]) -> Path:
    store = SqlitePlanStore(directory / "plans.sqlite3")
    for plan in plans:
        timings = plan["timings"]
        store.put(
            PlanRecord(
                id=plan["id"],
                created_at=datetime.fromisoformat(plan["created_at"]),
                status=plan["status"],
                reason=plan["reason"],
                heading_deg=plan["heading_deg"],
                miss_distance_m=plan["verification"]["miss_distance_m"],
                release_model="immediate",
                wall_ms=plan["solver"]["wall_ms"],
                queue_ms=timings["queue_ms"],
                solve_ms=timings["solve_ms"],
                total_ms=timings["total_ms"],
                replanned_from=None,
                plan_json=json.dumps(plan),
            )
        )
    store.close()
    return directory / "plans.sqlite3"


def test_read_only_store_at_start_serves_reads_and_refuses_writes(client, make_server, tmp_path):
    plans = [client.plan(small_request(), deadline_s=5).model_dump(mode="json") for _ in range(2)]
    directory = tmp_path / "ro"
    directory.mkdir()
    path = _seed_store(directory, plans)
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    path.chmod(0o444)
    directory.chmod(0o555)
    try:
        server = make_server(
            "ro", env={"FIREDROP_API_KEYS": API_KEY}, prefix=NO_OVERRIDE if ROOT else None
        ).start()
        server.wait_healthy()
        for plan in plans:
            served = httpx.get(f"{server.url}/v1/plans/{plan['id']}")
            assert served.status_code == 200
            assert served.json()["id"] == plan["id"]
            assert served.json()["trajectory"] == plan["trajectory"]
        page = httpx.get(server.url + "/v1/plans").json()
        assert {p["id"] for p in page["items"]} == {p["id"] for p in plans}

        refused = _post(server.url)
        assert refused.status_code == 503
        assert refused.json()["title"] == "Plan store read-only"
        assert "writable" in refused.json()["detail"]
        # Refused before solving: a plan that cannot be kept is not computed.
        assert (
            "firedrop_solve_duration_seconds_count" not in httpx.get(server.url + "/metrics").text
        )
        delete = httpx.delete(f"{server.url}/v1/plans/{plans[0]['id']}", headers=HEADERS)
        assert delete.status_code == 503
        ready = httpx.get(server.url + "/readyz")
        assert ready.status_code == 503
        assert ready.json()["readiness"]["store"] == "read_only"
        server.stop()
        assert "read-only" in server.log()
    finally:
        directory.chmod(0o755)
        path.chmod(0o644)
    assert hashlib.sha256(path.read_bytes()).hexdigest() == digest
    assert _integrity(path) == "ok"
