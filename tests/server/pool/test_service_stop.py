"""A graceful stop of a real service with a plan running, plans queued and clients waiting.

Issue 38: SIGTERM failed the plans being solved (stored as 500 "the solver worker was
killed by SIGTERM"), and clients waiting on ``wait=true`` got a text/plain 500 after
15 s while their plans were stored later under ids they never received. Now the
service takes no more work, gives every accepted job back to the store, answers each
waiting client 503 with its job's id and Location, and exits; the restart finishes
every job. SIGTERM goes to the whole process group, as systemd and a terminal's
Ctrl-C deliver it: the workers must not die of it.
"""

from __future__ import annotations

import concurrent.futures
import os
import signal
import sqlite3
import time

import httpx
from service_harness import API_KEY

HEADERS = {"X-API-Key": API_KEY}
ENV = {"FIREDROP_API_KEYS": API_KEY, "FIREDROP_WORKERS": "1"}
# Rounds of closed-loop Monte Carlo: seconds of solving, so the first plan is still
# being solved when the stop comes, on any machine.
SLOW = {"payload": {"mass_kg": 0.85}, "safety": {"max_ground_contact_probability": 1e-3}}
QUICK = {"payload": {"mass_kg": 0.85}, "nodes": {"approach": 12, "release": 4, "recovery": 12}}


def _post(url: str, body: dict, wait: bool) -> httpx.Response:
    params = {"wait": str(wait).lower(), "deadline_s": "10", "reuse": "false"}
    return httpx.post(url + "/v1/plans", params=params, json=body, headers=HEADERS, timeout=120)


def _until(condition, timeout_s: float) -> None:
    give_up = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < give_up, "timed out"
        time.sleep(0.05)


def _state(url: str, plan_id: str) -> str:
    return httpx.get(f"{url}/v1/plans/{plan_id}", timeout=10).json().get("state", "stored")


def test_a_graceful_stop_gives_every_job_back_and_the_restart_finishes_them(make_server):
    server = make_server("stop", env=ENV)
    server.start().wait_ready()
    running = _post(server.url, SLOW, wait=False).json()["id"]
    _until(lambda: _state(server.url, running) == "running", 60)
    queued = _post(server.url, QUICK, wait=False).json()["id"]
    with concurrent.futures.ThreadPoolExecutor(2) as waiters:
        waiting = [waiters.submit(_post, server.url, QUICK, True) for _ in range(2)]
        _until(lambda: server.readiness()["queue_depth"] == 3, 60)
        assert server.process is not None
        stopped_at = time.monotonic()
        os.killpg(server.process.pid, signal.SIGTERM)
        answers = [future.result(timeout=60) for future in waiting]
    assert server.process.wait(60) in (0, -signal.SIGTERM)
    assert time.monotonic() - stopped_at < 30.0

    ids = [running, queued]
    for answer in answers:
        assert answer.status_code == 503, answer.text
        assert answer.headers["content-type"] == "application/problem+json"
        problem = answer.json()
        assert problem["type"] == "urn:firedrop:problem:service-stopping"
        assert (
            answer.headers["location"] == problem["location"] == f"/v1/plans/{problem['plan_id']}"
        )
        assert problem["plan_id"] in problem["detail"] and "Retry-After" in answer.headers
        ids.append(problem["plan_id"])
    with sqlite3.connect(server.data_dir / "plans.sqlite3") as db:
        jobs = dict(db.execute("SELECT id, state || ':' || coalesce(claimed_by, '') FROM jobs"))
        assert db.execute("SELECT count(*) FROM plans").fetchone() == (0,)
    # Given back, not failed: queued and nobody's, for the next claimant.
    assert jobs == {plan_id: "queued:" for plan_id in ids}
    log = server.log()
    assert "Traceback" not in log and "timeout graceful shutdown exceeded" not in log

    again = make_server("stop", env=ENV, log_name="again.log")
    again.start().wait_ready()
    for plan_id in ids:
        _until(lambda plan_id=plan_id: _state(again.url, plan_id) == "stored", 240)
        plan = httpx.get(f"{again.url}/v1/plans/{plan_id}", timeout=10).json()
        assert plan["id"] == plan_id and plan["status"] in ("optimal", "infeasible")
