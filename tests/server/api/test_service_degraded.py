"""Degraded store, dying workers, tight deadlines, pollers: stored plans stay reachable.

The full disk is a real 4 MB tmpfs and the read-only store a real read-only
bind mount, both in a private mount namespace that a holder process keeps
alive, so the same disk outlives a server and a restart sees it as it was.
"""

from __future__ import annotations

import concurrent.futures
import json
import os
import signal
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from service_harness import API_KEY, Server, small_request

HEADERS = {"X-API-Key": API_KEY}


class Namespace:
    """A private mount namespace held open by a sleeping process; servers join it."""

    def __init__(self, setup: str, *paths: Path):
        script = f"{setup} && echo mounted && exec sleep 3600"
        self.holder = subprocess.Popen(
            ["unshare", "-m", "--propagation", "private", "sh", "-ec", script, *map(str, paths)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )
        assert self.holder.stdout is not None
        line = self.holder.stdout.readline()
        assert line.strip() == b"mounted", self.holder.stderr.read() if self.holder.stderr else b""

    @property
    def prefix(self) -> list[str]:
        return ["nsenter", "-t", str(self.holder.pid), "-m", "--"]

    def run(self, *command: str) -> str:
        return subprocess.run(
            [*self.prefix, *command], capture_output=True, text=True, check=True, timeout=60
        ).stdout

    def close(self) -> None:
        self.holder.kill()
        self.holder.wait(10)


@pytest.fixture
def namespaces() -> Iterator[list[Namespace]]:
    held: list[Namespace] = []
    yield held
    for namespace in held:
        namespace.close()


# No Monte Carlo: these tests fill, delete and read the store, and no test here reads a
# plan's risk; its 500 samples were three quarters of a small plan's CPU, and a plan without
# them is within a few per cent of the size (the full disk takes about as many).
QUIET = small_request(risk={"samples": 0})


def _post(url: str, **params) -> httpx.Response:
    return httpx.post(url + "/v1/plans", json=QUIET, params=params, headers=HEADERS, timeout=120)


def _wait_workers(server: Server, timeout_s: float = 240.0) -> None:
    server.wait_healthy()
    give_up = time.monotonic() + timeout_s
    while server.readiness()["workers_ready"] < 1:
        assert time.monotonic() < give_up, server.log()
        time.sleep(0.2)


def _fill(server: Server, most: int = 200) -> tuple[list[str], httpx.Response]:
    kept = []
    for _ in range(most):
        answer = _post(server.url)
        if answer.status_code != 201:
            return kept, answer
        kept.append(answer.json()["id"])
    raise AssertionError(f"{most} plans did not fill the disk")


def test_full_disk_deletes_restarts_and_reads(make_server, namespaces, tmp_path):
    data = tmp_path / "disk"
    data.mkdir()
    disk = Namespace('mount -t tmpfs -o size=4m firedrop-full "$0"', data)
    namespaces.append(disk)
    env = {"FIREDROP_API_KEYS": API_KEY}
    server = make_server("disk", env=env, prefix=disk.prefix).start()
    server.wait_ready()
    assert "plans.sqlite3-reserve" in disk.run("ls", str(data))
    kept, full = _fill(server)
    assert full.status_code == 507, full.text
    detail = full.json()["detail"]
    assert "DELETE /v1/plans/{id}" in detail and "no stored plan was lost" in detail
    assert str(data) not in full.text and "sqlite" not in full.text.lower()
    assert server.stop() in (0, -signal.SIGTERM)  # uvicorn re-raises SIGTERM once stopped.

    # Fill the disk to the last byte from outside the store, then restart on it: the
    # reserve makes room to start writable and to delete.
    disk.run("sh", "-c", f'cat /dev/zero > "{data}/ballast" 2>/dev/null || true')
    again = make_server("disk", env=env, prefix=disk.prefix, log_name="again.log").start()
    _wait_workers(again)  # Not "ready": readiness says the store is full.
    for plan_id in kept:
        assert httpx.get(f"{again.url}/v1/plans/{plan_id}").status_code == 200
    listed = httpx.get(again.url + "/v1/plans", params={"limit": 500}).json()["items"]
    assert {p["id"] for p in listed} == set(kept)
    assert httpx.get(again.url + "/readyz").json()["readiness"]["store"] == "full"
    assert httpx.delete(f"{again.url}/v1/plans/{kept[0]}", headers=HEADERS).status_code == 204
    assert httpx.get(f"{again.url}/v1/plans/{kept[0]}").status_code == 404
    # A new plan fits in the freed pages if the WAL has room too; either way it is clear.
    after = _post(again.url)
    assert after.status_code in (201, 507), after.text
    assert after.status_code == 201 or "free space" in after.json()["detail"]
    assert again.stop() in (0, -signal.SIGTERM)

    # No reserve left and not a byte free: it still starts, serves every plan, and says
    # what to do about the rest.
    disk.run(
        "sh",
        "-c",
        f'rm -f "{data}/plans.sqlite3-reserve"; '
        f'cat /dev/zero > "{data}/ballast2" 2>/dev/null || true',
    )
    assert "plans.sqlite3-reserve" not in disk.run("ls", str(data))
    last = make_server("disk", env=env, prefix=disk.prefix, log_name="last.log").start()
    last.wait_healthy()
    for plan_id in kept[1:]:
        assert httpx.get(f"{last.url}/v1/plans/{plan_id}").status_code == 200
    assert httpx.get(last.url + "/readyz").json()["readiness"]["store"] == "full"
    delete = httpx.delete(f"{last.url}/v1/plans/{kept[1]}", headers=HEADERS)
    assert delete.status_code in (204, 507), delete.text
    if delete.status_code == 507:
        assert "free space" in delete.json()["detail"]
    assert "Traceback" not in last.log() + again.log() + server.log()


def test_read_only_mount_starts_in_read_only_mode(make_server, namespaces, tmp_path):
    data = tmp_path / "ro"
    seed = make_server("ro", env={"FIREDROP_API_KEYS": API_KEY}).start()
    seed.wait_ready()
    ids = [_post(seed.url).json()["id"] for _ in range(3)]
    assert seed.stop() in (0, -signal.SIGTERM)  # A clean stop: no -wal file is left.
    assert not (data / "plans.sqlite3-wal").exists()

    mount = 'mount --bind "$0" "$0" && mount -o remount,bind,ro "$0"'
    ro = Namespace(mount, data)
    namespaces.append(ro)
    assert "Read-only" in ro.run("sh", "-c", f'touch "{data}/probe" 2>&1 || true')
    server = make_server(
        "ro", env={"FIREDROP_API_KEYS": API_KEY}, prefix=ro.prefix, log_name="ro.log"
    ).start()
    server.wait_healthy()
    for plan_id in ids:
        assert httpx.get(f"{server.url}/v1/plans/{plan_id}").status_code == 200
    page = httpx.get(server.url + "/v1/plans", params={"stored_after": 0}).json()
    assert [p["id"] for p in page["items"]] == ids

    refused = _post(server.url)
    assert refused.status_code == 503
    assert refused.json()["type"] == "urn:firedrop:problem:store-read-only"
    assert "FIREDROP_DATA_DIR" in refused.json()["detail"]
    assert str(data) not in refused.text
    delete = httpx.delete(f"{server.url}/v1/plans/{ids[0]}", headers=HEADERS)
    assert delete.status_code == 503
    ready = httpx.get(server.url + "/readyz")
    assert ready.status_code == 503 and ready.json()["readiness"]["store"] == "read_only"


def test_a_worker_that_dies_idle_is_replaced_before_it_gets_a_request(make_server):
    server = make_server("idle", env={"FIREDROP_API_KEYS": API_KEY}).start()
    server.wait_ready()
    assert _post(server.url).status_code == 201
    (victim,) = server.worker_pids()
    os.kill(victim, signal.SIGKILL)
    time.sleep(0.2)
    # Not ready at once: the dead worker is not reported idle.
    readiness = server.readiness()
    assert readiness["workers"][0]["state"] in ("failed", "starting"), readiness
    assert httpx.get(server.url + "/readyz").status_code == 503
    # A request now waits for the new worker (its warm-up) instead of failing with 500.
    answer = _post(server.url, deadline_s=30)
    assert answer.status_code == 201, answer.text
    assert victim not in server.worker_pids()
    assert server.readiness()["workers"][0]["restarts"] == 1


def test_a_new_shape_on_a_short_deadline_is_answered_not_killed(service, http):
    before = sum(w["restarts"] for w in service.readiness()["workers"])
    # Node counts no other test uses: the worker builds their problems first.
    request = small_request(nodes={"approach": 23, "release": 4, "recovery": 29})
    answer = http.post("/v1/plans", params={"deadline_s": 0.5}, json=request)
    assert answer.status_code == 201, answer.text
    assert answer.json()["status"] in ("optimal", "infeasible", "solver_failed")
    assert sum(w["restarts"] for w in service.readiness()["workers"]) == before


def test_a_replan_on_the_shortest_deadline_is_answered(http):
    plan = http.post("/v1/plans", json=small_request()).json()
    sample = plan["trajectory"][3]  # Early in the approach, as the tracker would report it.
    state = {k: sample[k] for k in ("position_m", "velocity_mps", "pitch_rad")}
    answer = http.post(
        f"/v1/plans/{plan['id']}/replan", params={"deadline_s": 0.5}, json={"state": state}
    )
    assert answer.status_code == 201, answer.text
    assert answer.json()["timings"]["solve_ms"] < 0.5e3 + 3e3  # The budget and its grace.


def test_a_poller_syncing_by_seq_misses_no_plan(service, http):
    start = http.get("/v1/plans", params={"limit": 1}).json()["items"]
    after = max((p["seq"] for p in start), default=0)
    # Slow and fast plans at once: the slow one is accepted first and stored last.
    slow = small_request(nodes={"approach": 60, "release": 4, "recovery": 60})
    with concurrent.futures.ThreadPoolExecutor(3) as threads:
        answers = [
            threads.submit(http.post, "/v1/plans", json=body)
            for body in (slow, small_request(), small_request())
        ]
        made = {a.result().json()["id"] for a in answers}
    seen: list[dict] = []
    cursor = after
    while True:
        page = http.get("/v1/plans", params={"stored_after": cursor, "limit": 2}).json()
        if not page["items"]:
            break
        seen += page["items"]
        cursor = page["items"][-1]["seq"]
    seqs = [p["seq"] for p in seen]
    assert seqs == sorted(seqs) and len(set(seqs)) == len(seqs)
    assert made <= {p["id"] for p in seen}

    # Deleting the newest plan never hands its number to the next one.
    newest = seen[-1]
    assert http.delete(f"/v1/plans/{newest['id']}").status_code == 204
    fresh = http.post("/v1/plans", json=small_request()).json()
    listed = http.get("/v1/plans", params={"stored_after": cursor}).json()["items"]
    assert [p["id"] for p in listed] == [fresh["id"]]
    assert listed[0]["seq"] > newest["seq"]


def test_seq_with_a_cursor_is_422(http):
    response = http.get("/v1/plans", params={"stored_after": 3, "cursor": "abc"})
    assert response.status_code == 422
    assert response.json()["errors"][0]["loc"] == "stored_after"


def test_problems_show_no_internals(service, http):
    missing = http.get("/v1/plans/" + "x" * 40)
    readiness = httpx.get(service.url + "/readyz").text
    for text in (missing.text, readiness):
        assert "pid" not in json.loads(text).__repr__()
        assert "/tmp" not in text and "sqlite" not in text.lower()


def test_deletes_go_on_working_on_a_full_disk_and_make_room_for_plans(
    make_server, namespaces, tmp_path
):
    """Issue 38: on a 3 MB tmpfs filled to 507, DELETEs answered 204, 507, 507 and the
    next plan was still 507. Now every delete is 204 while the disk stays full, and a
    plan fits where deleted ones were."""
    data = tmp_path / "small"
    data.mkdir()
    disk = Namespace('mount -t tmpfs -o size=3m firedrop-small "$0"', data)
    namespaces.append(disk)
    server = make_server("small", env={"FIREDROP_API_KEYS": API_KEY}, prefix=disk.prefix)
    server.start().wait_ready()
    kept, full = _fill(server, most=40)
    assert full.status_code == 507, full.text
    detail = full.json()["detail"]
    assert "this needs about" in detail and "left by deleted plans" in detail
    assert "DELETE /v1/plans/{id} about" in detail
    for n, plan_id in enumerate(kept[:3]):
        # Whatever the last delete gave back to the disk is taken again first.
        disk.run("sh", "-c", f'cat /dev/zero > "{data}/ballast{n}" 2>/dev/null || true')
        assert disk.run("sh", "-c", f'df --output=avail "{data}" | tail -1').strip() == "0"
        answer = httpx.delete(f"{server.url}/v1/plans/{plan_id}", headers=HEADERS)
        assert answer.status_code == 204, answer.text
    # The deleted plans' pages take new plans, the disk full again.
    disk.run("sh", "-c", f'cat /dev/zero > "{data}/ballast3" 2>/dev/null || true')
    after = _post(server.url)
    assert after.status_code == 201, after.text
    for plan_id in kept[3:]:
        answer = httpx.delete(f"{server.url}/v1/plans/{plan_id}", headers=HEADERS)
        assert answer.status_code == 204, answer.text
    listed = httpx.get(server.url + "/v1/plans", params={"limit": 500}).json()["items"]
    assert {p["id"] for p in listed} == {after.json()["id"]}
    assert "Traceback" not in server.log()
