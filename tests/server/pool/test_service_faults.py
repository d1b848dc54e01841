"""Faults of the solver pool and of the service process, on a real server.

A worker killed with SIGKILL mid-solve, a worker that overruns its deadline,
the service killed and restarted: each time the one request concerned gets
a clear 5xx problem, every other request and every stored plan is untouched.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import json
import os
import signal
import sqlite3
import time

import httpx
import pytest
from service_harness import API_KEY, Server, serving, small_request

# A shape no other request uses: its solver is built on first use, which
# together with the solve keeps the worker busy for seconds.
HEAVY = {
    "payload": {"mass_kg": 0.85, "release": {"model": "bucket"}},
    "nodes": {"approach": 190, "release": 20, "recovery": 190},
    "environment": {"wind": {"speed_mps": 3.0, "from_bearing_deg": 135.0}},
}


@pytest.fixture(scope="module")
def data_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("faults") / "data"


@pytest.fixture(scope="module")
def fault_server(data_dir):
    env = {
        "FIREDROP_WORKERS": "2",
        "FIREDROP_API_KEYS": API_KEY,
        "FIREDROP_KILL_GRACE_S": "0",
        "FIREDROP_MAX_NODES_TOTAL": "600",
        "FIREDROP_MAX_DEADLINE_S": "60",
    }
    with serving(data_dir, env=env, log_name="fault.log") as server:
        yield server


def _busy_worker(server: Server, timeout_s: float = 30.0) -> int:
    give_up = time.monotonic() + timeout_s
    while time.monotonic() < give_up:
        busy = [w for w in server.readiness()["workers"] if w["state"] == "busy"]
        if busy:
            return server.busiest_worker()
        time.sleep(0.02)
    raise AssertionError("no worker took the request")


def test_a_worker_killed_mid_solve_fails_only_its_request(fault_server):
    with concurrent.futures.ThreadPoolExecutor(2) as threads:
        heavy = threads.submit(fault_server.post_plan, HEAVY, deadline_s=60)
        victim = _busy_worker(fault_server)
        light = threads.submit(fault_server.post_plan, small_request(), deadline_s=30)
        time.sleep(0.3)  # Let the light request reach the other worker.
        os.kill(victim, signal.SIGKILL)
        heavy_answer, light_answer = heavy.result(120), light.result(120)

    assert heavy_answer.status_code == 500, heavy_answer.text
    assert heavy_answer.headers["content-type"] == "application/problem+json"
    problem = heavy_answer.json()
    assert problem["title"] == "Solver worker died"
    assert "SIGKILL" in problem["detail"] and "again" in problem["detail"]
    assert "Traceback" not in heavy_answer.text
    # The other request did not notice.
    assert light_answer.status_code == 201, light_answer.text

    readiness = fault_server.wait_workers(2)
    assert victim not in fault_server.worker_pids()
    assert "pid" not in json.dumps(readiness)
    assert sum(w["restarts"] for w in readiness["workers"]) == 1
    metrics = httpx.get(fault_server.url + "/metrics").text
    assert 'firedrop_worker_restarts_total{reason="crashed"} 1.0' in metrics
    # And the next request is served.
    assert fault_server.post_plan(small_request()).status_code == 201


def test_an_async_job_whose_worker_dies_reports_it_when_polled(fault_server):
    accepted = fault_server.post_plan(HEAVY, wait="false", deadline_s=60)
    assert accepted.status_code == 202
    victim = _busy_worker(fault_server)
    os.kill(victim, signal.SIGKILL)
    poll = fault_server.answer(accepted, timeout_s=60)
    assert poll.status_code == 500
    assert poll.json()["title"] == "Solver worker died"
    fault_server.wait_workers(2)


def test_a_worker_past_its_deadline_is_stopped_and_replaced(fault_server):
    # Grace is 0 on this server. Every solve stops itself at the deadline plus 0.5 s,
    # and a plan whose builds dominate can finish inside 0.5 s of solving; but a
    # risk-bounded round runs at least 1 s (MIN_ROUND_BUDGET_S), past the shortest
    # deadline (0.5 s) and its kill, whatever its builds took.
    accepted = fault_server.post_plan(
        HEAVY
        | {
            "nodes": {"approach": 180, "release": 20, "recovery": 190},
            "safety": {"max_ground_contact_probability": 0.01},
        },
        deadline_s=0.5,
        wait="false",
    )
    assert accepted.status_code == 202
    answer = fault_server.answer(accepted)
    assert answer.status_code == 504, answer.text
    problem = answer.json()
    assert problem["title"] == "Deadline exceeded"
    assert "deadline_s" in problem["detail"]
    fault_server.wait_workers(2)
    metrics = httpx.get(fault_server.url + "/metrics").text
    assert 'firedrop_worker_restarts_total{reason="deadline"} 1.0' in metrics
    assert fault_server.post_plan(small_request()).status_code == 201


# Seconds of closed-loop Monte Carlo rounds, on shapes every worker has built.
SLOW = small_request(safety={"max_ground_contact_probability": 1e-3}, risk={"samples": 5000})


def _gone(pid: int) -> bool:
    try:
        state = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()[0]
    except OSError:
        return True
    return state == "Z"


def _until(condition, timeout_s: float) -> float:
    """Seconds until ``condition()`` held (an AssertionError after ``timeout_s``)."""
    started = time.monotonic()
    while not condition():
        assert time.monotonic() - started < timeout_s, "timed out"
        time.sleep(0.1)
    return time.monotonic() - started


def _states(server: Server) -> list[str]:
    return [w["state"] for w in server.readiness()["workers"]]


def test_a_stopped_worker_is_replaced_within_its_deadline_and_its_plan_retried(fault_server):
    """Issue 38: a plan at deadline_s=20 whose worker was SIGSTOPped got 202 after 24 s,
    the worker was never killed and /readyz said "2 of 2 workers ready" throughout."""
    accepted = fault_server.post_plan(SLOW, deadline_s=20, wait="false")
    assert accepted.status_code == 202, accepted.text
    victim = _busy_worker(fault_server)
    os.kill(victim, signal.SIGSTOP)
    try:
        _until(lambda: "stalled" in _states(fault_server), 8)
        assert "stopped answering" in fault_server.readiness()["detail"]
        # Killed and replaced within its deadline plus grace (0 here), not at its end.
        assert _until(lambda: _gone(victim), 20) < 20
    finally:
        with contextlib.suppress(ProcessLookupError):  # gone, as it should be
            os.kill(victim, signal.SIGCONT)
    plan = fault_server.answer(accepted, timeout_s=120)
    assert plan.status_code == 200, plan.text  # retried on the other worker
    assert plan.json()["status"] in ("optimal", "infeasible")
    notes = [w.get("note") or "" for w in fault_server.readiness()["workers"]]
    assert any("stopped answering" in note for note in notes), notes
    fault_server.wait_workers(2)
    metrics = httpx.get(fault_server.url + "/metrics").text
    assert 'firedrop_worker_restarts_total{reason="stalled"} 1.0' in metrics


def test_a_stopped_idle_worker_takes_no_plan_and_is_replaced(fault_server):
    fault_server.wait_workers(2)
    victim = fault_server.worker_pids()[0]
    os.kill(victim, signal.SIGSTOP)
    try:
        _until(lambda: "stalled" in _states(fault_server), 8)
        # Meanwhile plans go to the worker that answers.
        assert fault_server.post_plan(small_request(), deadline_s=10).status_code == 201
        _until(lambda: _gone(victim), 30)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.kill(victim, signal.SIGCONT)
    notes = [w.get("note") or "" for w in fault_server.wait_workers(2)["workers"]]
    assert any("stopped answering while idle" in note for note in notes), notes


def _all_plans(url: str) -> dict[str, dict]:
    plans, cursor = {}, None
    while True:
        params = {"limit": 100, **({"cursor": cursor} if cursor else {})}
        page = httpx.get(url + "/v1/plans", params=params, timeout=30).json()
        for item in page["items"]:
            plans[item["id"]] = httpx.get(f"{url}/v1/plans/{item['id']}", timeout=30).json()
        cursor = page["next_cursor"]
        if not cursor:
            return plans


def test_killed_and_restarted_server_keeps_every_plan(fault_server, data_dir):
    for _ in range(3):
        assert fault_server.post_plan(small_request()).status_code == 201
    before = _all_plans(fault_server.url)
    assert len(before) >= 5
    workers = fault_server.children()
    assert workers, "the workers should be in the service's process group"

    fault_server.kill()  # SIGKILL: no shutdown code runs.
    give_up = time.monotonic() + 10
    while time.monotonic() < give_up and any(_alive(pid) for pid in workers):
        time.sleep(0.1)
    assert not any(_alive(pid) for pid in workers), "workers outlived the killed service"

    with sqlite3.connect(f"file:{data_dir / 'plans.sqlite3'}?mode=ro", uri=True) as db:
        assert db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"

    restarted = Server(data_dir, env={"FIREDROP_WORKERS": "1"}, log_name="restart.log").start()
    try:
        restarted.wait_healthy()
        after = _all_plans(restarted.url)
        assert after == before
        # A clean stop and start keeps them too. (uvicorn re-raises the signal it caught.)
        assert restarted.stop() in (0, -signal.SIGTERM)
        assert "Application shutdown complete" in restarted.log()
        again = Server(data_dir, env={"FIREDROP_WORKERS": "1"}, log_name="again.log").start()
        try:
            again.wait_healthy()
            assert _all_plans(again.url) == before
        finally:
            again.cleanup()
    finally:
        restarted.cleanup()


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().split()[2] != "Z"
    except FileNotFoundError:
        return False


def test_the_plan_json_in_the_store_is_the_plan_served(data_dir):
    with sqlite3.connect(f"file:{data_dir / 'plans.sqlite3'}?mode=ro", uri=True) as db:
        rows = db.execute(
            "SELECT id, plan_json, queue_ms, solve_ms, total_ms FROM plans"
        ).fetchall()
    assert rows
    for plan_id, text, queue_ms, solve_ms, total_ms in rows:
        plan = json.loads(text)
        assert plan["id"] == plan_id
        assert plan["request"]["payload"]["mass_kg"] == 0.85
        assert plan["timings"]["solve_ms"] == pytest.approx(solve_ms)
        assert 0 <= queue_ms and solve_ms <= total_ms
