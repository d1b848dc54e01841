"""The plan store's contract, run against both stores: SQLite and a real PostgreSQL server.

Every test here takes the ``store`` fixture (tests/server/conftest.py), once
per implementation; what only one of them does (WAL files, quotas, connection
loss) has its own file.
"""

from __future__ import annotations

import json
from datetime import timedelta

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from made_up_records import T0, job, plan


def test_round_trip_order_and_filters(store):
    for i in range(5):
        store.put(plan(f"p{i}", T0 + timedelta(seconds=i), "infeasible" if i == 2 else "optimal"))
    assert store.count() == 5
    assert [r.id for r in store.list(limit=10)] == ["p4", "p3", "p2", "p1", "p0"]
    page = store.list(limit=2)
    rest = store.list(limit=10, before=(page[-1].created_at, page[-1].id))
    assert [r.id for r in rest] == ["p2", "p1", "p0"]
    assert [r.id for r in store.list(limit=10, since=T0 + timedelta(seconds=3))] == ["p4", "p3"]
    assert [r.id for r in store.list(limit=10, until=T0 + timedelta(seconds=1))] == ["p0"]
    assert [r.id for r in store.list(limit=10, status="infeasible")] == ["p2"]
    got = store.get("p3")
    assert got is not None and json.loads(got.plan_json)["id"] == "p3"
    assert got.created_at == T0 + timedelta(seconds=3)
    assert got.summary()["release_model"] == "immediate" and got.total_ms == 101.0
    # Listings leave the plan JSON out: pages stay small.
    assert all(r.plan_json == "" for r in store.list(limit=10))
    assert store.delete("p3") and not store.delete("p3") and store.get("p3") is None
    assert store.get("never") is None and store.health() == "ok"


def test_seq_numbers_in_store_order_and_is_never_reused(store):
    # Stored out of created_at order: a sync by seq follows the store, not the clock.
    for i, offset in enumerate([5, 1, 3]):
        store.put(plan(f"s{i}", T0 + timedelta(seconds=offset)))
    seqs = {r.id: r.seq for r in store.list(limit=10)}
    assert seqs["s0"] < seqs["s1"] < seqs["s2"]
    synced = store.list(limit=10, stored_after=seqs["s0"])
    assert [r.id for r in synced] == ["s1", "s2"]
    store.delete("s2")
    store.put(plan("s3", T0))
    assert store.get("s3").seq > seqs["s2"]
    # Filters combine with the sync position.
    assert [r.id for r in store.list(limit=10, stored_after=0, status="optimal")] == [
        "s0",
        "s1",
        "s3",
    ]


@settings(
    max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    offsets=st.lists(st.integers(min_value=0, max_value=4), min_size=0, max_size=12),
    page_size=st.integers(min_value=1, max_value=5),
)
def test_pages_cover_every_plan_exactly_once(store, offsets, page_size):
    """Many plans share a created_at (the same microsecond): the id breaks the tie."""
    for old in store.list(limit=1000):
        store.delete(old.id)
    ids = [f"h{i:02d}" for i in range(len(offsets))]
    for plan_id, offset in zip(ids, offsets, strict=True):
        store.put(plan(plan_id, T0 + timedelta(milliseconds=offset)))
    seen: list[str] = []
    before = None
    while True:
        page = store.list(limit=page_size, before=before)
        seen += [r.id for r in page]
        if len(page) < page_size:
            break
        before = (page[-1].created_at, page[-1].id)
    newest_first = sorted(zip(offsets, ids, strict=True), reverse=True)
    assert seen == [plan_id for _, plan_id in newest_first]
    # The sync by seq, page by page, sees each exactly once too, in store order.
    synced: list[str] = []
    after = 0
    while page := store.list(limit=page_size, stored_after=after):
        synced += [r.id for r in page]
        after = page[-1].seq
    assert synced == ids


def test_a_job_is_stored_claimed_and_finished_into_its_plan(store):
    store.add_job(job("j1"), "replica-a", lease_s=30.0)
    waiting = store.get_job("j1")
    assert waiting is not None and waiting.state == "queued" and waiting.claimed_by == "replica-a"
    assert store.renew_leases("replica-a", {"j1": "running"}, 30.0) == {"j1"}
    assert store.get_job("j1").state == "running"
    # Another replica's completion is refused: it does not hold the claim.
    assert not store.finish_job("j1", "replica-b", plan("j1", T0))
    assert store.get("j1") is None
    assert store.finish_job("j1", "replica-a", plan("j1", T0))
    assert store.get_job("j1") is None and store.get("j1") is not None
    assert not store.finish_job("j1", "replica-a", plan("j1", T0))  # never twice


def test_a_failed_job_keeps_its_problem_for_pollers_then_goes(store):
    store.add_job(job("f1"), "replica-a", lease_s=30.0)
    problem = json.dumps({"status": 504, "detail": "the deadline passed"})
    assert store.fail_job("f1", "replica-a", problem, keep_s=60.0)
    failed = store.get_job("f1")
    assert failed is not None and failed.state == "failed" and failed.problem_json == problem
    # Nobody claims a failed job.
    assert store.claim_jobs("replica-b", 30.0, limit=10) == []
    store.add_job(job("f2"), "replica-a", lease_s=30.0)
    assert store.fail_job("f2", "replica-a", problem, keep_s=0.0)
    assert store.get_job("f2") is None  # past its retention
    store.claim_jobs("replica-a", 30.0, limit=1)  # prunes it
    assert not store.delete_job("f2")


def test_released_jobs_are_claimed_oldest_first_and_once(store):
    for i in range(4):
        store.add_job(job(f"r{i}", T0 + timedelta(seconds=3 - i)), "replica-a", lease_s=30.0)
        store.release_job(f"r{i}", "replica-a")
    first = store.claim_jobs("replica-b", 30.0, limit=3)
    assert [j.id for j in first] == ["r3", "r2", "r1"]
    assert all(j.claimed_by == "replica-b" for j in first)
    assert json.loads(first[0].payload_json)["request"]["payload"]["mass_kg"] == 0.85
    assert first[0].created_at == T0 and first[0].deadline_s == 5.0
    assert [j.id for j in store.claim_jobs("replica-b", 30.0, limit=3)] == ["r0"]
    assert store.claim_jobs("replica-b", 30.0, limit=3) == []
    assert store.delete_job("r0") and store.get_job("r0") is None


def test_a_job_whose_lease_ended_is_taken_over(store):
    store.add_job(job("l1"), "replica-a", lease_s=0.0)
    taken = store.claim_jobs("replica-b", 30.0, limit=5)
    assert [j.id for j in taken] == ["l1"]
    # The replica that lost it can neither renew nor complete it.
    assert store.renew_leases("replica-a", {"l1": "running"}, 30.0) == set()
    assert not store.finish_job("l1", "replica-a", plan("l1", T0))
    assert store.finish_job("l1", "replica-b", plan("l1", T0))
