"""Durable jobs: real ``firedrop serve`` replicas sharing a real PostgreSQL database.

Replica B is ready for the whole module; each test starts another replica
beside it. The replica to be killed has its workers stopped (SIGSTOP) first:
it accepts jobs but cannot finish any, however fast this machine, so the jobs
it dies with are unfinished for certain. Leases are short
(FIREDROP_JOB_LEASE_S=2) so that a dead replica's jobs are taken over soon.
"""

from __future__ import annotations

import os
import signal
import sqlite3
import time

import httpx
import psycopg
import pytest
from service_harness import Server, serving, small_request

LEASE_ENV = {"FIREDROP_JOB_LEASE_S": "2", "FIREDROP_LOG_LEVEL": "info"}
# A generous deadline: on a loaded machine a small plan can take many seconds.
DEADLINE = {"deadline_s": "25"}


@pytest.fixture(scope="module")
def shared_db(pg_cluster) -> str:
    return pg_cluster.create_database()


@pytest.fixture(scope="module")
def replica_b(shared_db, tmp_path_factory):
    env = {**LEASE_ENV, "FIREDROP_DATABASE_URL": shared_db}
    with serving(tmp_path_factory.mktemp("replica-b") / "data", env=env) as server:
        yield server


def _post_async(url: str, count: int) -> list[str]:
    ids = []
    for _ in range(count):
        answer = httpx.post(
            url + "/v1/plans",
            params={"wait": "false", **DEADLINE},
            json=small_request(),
            timeout=30,
        )
        assert answer.status_code == 202, answer.text
        ids.append(answer.json()["id"])
    return ids


def _poll_until_stored(url: str, plan_id: str, timeout_s: float = 120.0) -> dict:
    give_up = time.monotonic() + timeout_s
    while time.monotonic() < give_up:
        answer = httpx.get(f"{url}/v1/plans/{plan_id}", timeout=10)
        if answer.status_code == 200:
            return answer.json()
        assert answer.status_code == 202, answer.text
        time.sleep(0.3)
    raise AssertionError(f"plan {plan_id} not stored after {timeout_s} s")


def _freeze_workers(server: Server) -> None:
    """SIGSTOP the replica's worker processes: its jobs wait in its queue."""
    give_up = time.monotonic() + 60
    while not server.children():
        assert time.monotonic() < give_up, "the replica started no worker"
        time.sleep(0.1)
    for pid in server.children():
        os.kill(pid, signal.SIGSTOP)


def _kill_9(server: Server) -> None:
    """SIGKILL the replica and its workers at once, as a machine dying would."""
    assert server.process is not None
    os.killpg(server.process.pid, signal.SIGKILL)
    server.process.wait(10)


def test_a_plan_posted_to_one_replica_is_read_from_the_other(replica_b, shared_db, make_server):
    replica_a = make_server("replica-a", env={**LEASE_ENV, "FIREDROP_DATABASE_URL": shared_db})
    replica_a.start().wait_healthy()
    made = httpx.post(
        replica_b.url + "/v1/plans", params=DEADLINE, json=small_request(), timeout=120
    )
    assert made.status_code in (201, 202), made.text
    plan = made.json()
    if made.status_code == 202:  # Still solving when the wait ended: it finishes anyway.
        plan = _poll_until_stored(replica_b.url, plan["id"])
    assert httpx.get(f"{replica_a.url}/v1/plans/{plan['id']}").json() == plan
    listed = httpx.get(replica_a.url + "/v1/plans", params={"stored_after": 0}).json()["items"]
    assert plan["id"] in [p["id"] for p in listed]
    # Deleted through A, gone for B.
    assert httpx.delete(f"{replica_a.url}/v1/plans/{plan['id']}").status_code == 204
    assert httpx.get(f"{replica_b.url}/v1/plans/{plan['id']}").status_code == 404
    assert "PostgreSQL postgres@127.0.0.1" in replica_a.log()


def test_kill_9_of_a_replica_holding_jobs_the_other_finishes_every_one(
    replica_b, shared_db, make_server
):
    replica_a = make_server("replica-a", env={**LEASE_ENV, "FIREDROP_DATABASE_URL": shared_db})
    replica_a.start().wait_healthy()
    _freeze_workers(replica_a)
    ids = _post_async(replica_a.url, 4)
    # B reports A's jobs while A holds them: polling works from any replica.
    waiting = httpx.get(f"{replica_b.url}/v1/plans/{ids[0]}")
    assert waiting.status_code == 202 and waiting.json()["state"] == "queued"
    _kill_9(replica_a)
    with psycopg.connect(shared_db) as db:
        held = db.execute("SELECT count(*) FROM jobs WHERE id = ANY(%s)", (ids,)).fetchone()
    assert held == (4,), "every job A accepted is in the database, unfinished"

    plans = [_poll_until_stored(replica_b.url, plan_id) for plan_id in ids]
    assert [p["id"] for p in plans] == ids and all(p["status"] for p in plans)
    with psycopg.connect(shared_db) as db:
        assert db.execute("SELECT count(*) FROM jobs").fetchone() == (0,)
        stored = db.execute("SELECT id FROM plans WHERE id = ANY(%s)", (ids,)).fetchall()
    assert sorted(r[0] for r in stored) == sorted(ids)
    # Each job taken over once, none twice.
    log = replica_b.log()
    assert all(log.count(f"job {plan_id} taken from the queue") == 1 for plan_id in ids)


def test_sqlite_jobs_accepted_before_a_kill_9_are_finished_after_the_restart(make_server):
    first = make_server("box", env=LEASE_ENV)
    first.start().wait_healthy()
    _freeze_workers(first)
    ids = _post_async(first.url, 3)
    _kill_9(first)
    with sqlite3.connect(first.data_dir / "plans.sqlite3") as db:
        assert db.execute("SELECT count(*) FROM jobs").fetchone() == (3,)
    again = make_server("box", env=LEASE_ENV, log_name="restart.log")
    again.start().wait_ready()
    for plan_id in ids:
        assert _poll_until_stored(again.url, plan_id)["id"] == plan_id
    with sqlite3.connect(first.data_dir / "plans.sqlite3") as db:
        assert db.execute("SELECT count(*) FROM jobs").fetchone() == (0,)


def test_a_graceful_stop_gives_the_unstarted_jobs_back_at_once(make_server):
    server = make_server("stopping", env=LEASE_ENV)
    server.start().wait_healthy()
    _freeze_workers(server)
    ids = _post_async(server.url, 2)
    assert server.stop(signal.SIGTERM) in (0, -signal.SIGTERM)  # uvicorn re-raises it
    with sqlite3.connect(server.data_dir / "plans.sqlite3") as db:
        rows = db.execute("SELECT id, state, claimed_by FROM jobs ORDER BY created_us").fetchall()
    # Not failed, not held: the next replica (or this one restarted) takes them at once.
    assert rows == [(ids[0], "queued", None), (ids[1], "queued", None)]


def test_an_unreachable_database_at_start_is_one_sentence_and_exit_1(make_server):
    from service_harness import free_port

    url = f"postgresql://firedrop:hunter2-pw@127.0.0.1:{free_port()}/firedrop"
    server = make_server("nodb", env={"FIREDROP_DATABASE_URL": url}).start()
    assert server.process is not None
    assert server.process.wait(60) == 1
    log = server.log()
    assert "cannot open the PostgreSQL plan store (firedrop@127.0.0.1:" in log
    assert "FIREDROP_DATABASE_URL" in log
    assert "hunter2-pw" not in log and "Traceback" not in log
