"""Plans answered again from the store: the request key column, its look-up, its migration.

The look-up runs against both stores (the ``store`` fixture); the migrations
upgrade a database written by the schema before the key (SQLite version 3,
PostgreSQL version 2) with plans in it, and every plan must survive.
"""

from __future__ import annotations

import dataclasses
import json
import sqlite3
from datetime import timedelta

import hypothesis
import hypothesis.strategies as st
import psycopg
from made_up_records import T0, job, plan, sqlite_at_version

from server.api.plan_reuse import _dumps, copied_plan
from server.store import PlanRecord, SqlitePlanStore
from server.store.postgres.schema import MIGRATIONS, SCHEMA_VERSION
from server.store.postgres.store import PostgresPlanStore
from server.store.rows import LISTED_FIELDS, SQLITE, to_us
from server.store.sqlite import store as sqlite_store


def keyed(plan_id: str, key: str | None, offset_s: int = 0, **fields) -> PlanRecord:
    return dataclasses.replace(
        plan(plan_id, T0 + timedelta(seconds=offset_s)), request_key=key, **fields
    )


def test_the_newest_plan_with_the_key_is_found_with_its_plan(store):
    store.put(keyed("old", "k1", 0))
    store.put(keyed("other", "k2", 1))
    store.put(keyed("unkeyed", None, 2))
    store.put(keyed("copy", "k1", 3, reused_from="old"))
    found = store.find_reusable("k1")
    assert found is not None and found.id == "copy" and found.reused_from == "old"
    assert found.request_key == "k1" and json.loads(found.plan_json)["id"] == "copy"
    assert store.get("copy").reused_from == "old" and store.get("old").reused_from is None
    assert store.find_reusable("k2").id == "other"
    assert store.find_reusable("k3") is None
    # Deleting the newest leaves the older one to answer; deleting both, nothing.
    assert store.delete("copy") and store.find_reusable("k1").id == "old"
    assert store.delete("old") and store.find_reusable("k1") is None


def test_a_job_finished_into_a_keyed_plan_is_found(store):
    store.add_job(job("j1"), "replica-a", lease_s=30.0)
    assert store.find_reusable("kj") is None
    assert store.finish_job("j1", "replica-a", keyed("j1", "kj"))
    assert store.find_reusable("kj").id == "j1"


def _version_3_file(path) -> None:
    """A plan store as firedrop wrote it before the key (schema 3), with two plans."""
    db = sqlite_at_version(path, 3)
    for seq, record in enumerate([plan("v3-a", T0), plan("v3-b", T0 + timedelta(seconds=1))], 1):
        db.execute(
            f"INSERT INTO plans ({SQLITE.columns(LISTED_FIELDS)}, plan_json, seq) VALUES "
            "(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (
                record.id,
                to_us(record.created_at),
                record.status,
                record.reason,
                record.heading_deg,
                record.miss_distance_m,
                record.release_model,
                record.wall_ms,
                record.queue_ms,
                record.solve_ms,
                record.total_ms,
                record.replanned_from,
                record.plan_json,
                seq,
            ),
        )
    db.execute("UPDATE store_sequence SET last_seq = 2")
    db.close()


def test_sqlite_version_3_upgrades_and_keeps_every_plan(tmp_path):
    path = tmp_path / "plans.sqlite3"
    _version_3_file(path)
    store = SqlitePlanStore(path)
    try:
        assert {r.id for r in store.list(limit=10)} == {"v3-a", "v3-b"}
        old = store.get("v3-b")
        assert old.seq == 2 and json.loads(old.plan_json)["id"] == "v3-b"
        assert old.request_key is None and old.reused_from is None
        store.put(keyed("v4", "k"))
        assert store.find_reusable("k").id == "v4" and store.get("v4").seq == 3
        assert store.integrity() == "ok"
    finally:
        store.close()
    db = sqlite3.connect(path)
    assert db.execute("PRAGMA user_version").fetchone()[0] == sqlite_store.SCHEMA_VERSION
    indexes = {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type = 'index'")}
    assert "plans_request_key" in indexes
    # The look-up is an index probe, not a scan of every plan.
    query_plan = db.execute(
        "EXPLAIN QUERY PLAN SELECT * FROM plans WHERE request_key = ? ORDER BY seq DESC LIMIT 1",
        ("k",),
    ).fetchall()
    assert any("plans_request_key" in str(row) for row in query_plan), query_plan
    db.close()


def test_postgres_version_2_upgrades_and_keeps_every_plan(pg_url):
    with psycopg.connect(pg_url, autocommit=True) as db:
        db.execute(
            "CREATE TABLE firedrop_migrations (version integer PRIMARY KEY, "
            "applied_at timestamptz NOT NULL DEFAULT now())"
        )
        for version, step in enumerate(MIGRATIONS[:2], 1):
            db.execute(step.encode())
            db.execute("INSERT INTO firedrop_migrations (version) VALUES (%s)", (version,))
        for seq, plan_id in enumerate(["v2-a", "v2-b"], 1):
            db.execute(
                "INSERT INTO plans (id, created_at, status, release_model, wall_ms, queue_ms, "
                "solve_ms, total_ms, plan_json, seq) VALUES "
                "(%s, %s, 'optimal', 'immediate', 1, 0, 1, 1, %s, %s)",
                (plan_id, T0, json.dumps({"id": plan_id}), seq),
            )
        db.execute("UPDATE store_sequence SET last_seq = 2")
    store = PostgresPlanStore(pg_url)
    try:
        assert {r.id for r in store.list(limit=10)} == {"v2-a", "v2-b"}
        assert store.get("v2-a").request_key is None and store.find_reusable("k") is None
        store.put(keyed("v3", "k"))
        assert store.find_reusable("k").id == "v3" and store.get("v3").seq == 3
    finally:
        store.close()
    with psycopg.connect(pg_url) as db:
        versions = [r[0] for r in db.execute("SELECT version FROM firedrop_migrations ORDER BY 1")]
        assert versions == list(range(1, SCHEMA_VERSION + 1))
        index = db.execute("SELECT indexdef FROM pg_indexes WHERE indexname = 'plans_request_key'")
        assert "WHERE (request_key IS NOT NULL)" in index.fetchone()[0]


@hypothesis.settings(max_examples=60, deadline=None)
@hypothesis.example(body={"name": "lone \ud800 surrogate", "n": [1e-05, 2**53]})
@hypothesis.given(
    body=st.dictionaries(
        st.text(min_size=1, max_size=8),
        st.recursive(
            st.none()
            | st.booleans()
            | st.integers(-(2**53), 2**53)
            | st.text(max_size=12)
            | st.floats(allow_nan=False, allow_infinity=False),
            lambda inner: (
                st.lists(inner, max_size=4)
                | st.dictionaries(st.text(max_size=4), inner, max_size=4)
            ),
            max_leaves=20,
        ),
        max_size=6,
    )
)
def test_a_copy_carries_the_stored_plan_value_for_value_with_its_own_id_request_and_timings(body):
    # Any JSON the store holds, including an escaped lone surrogate, which pydantic-core's
    # parser refuses and an older version's plan may carry.
    source_plan = {
        **body,
        "id": "source",
        "created_at": "then",
        "replanned_from": "r",
        "request": {"name": "x"},
        "timings": {"solve_ms": 9.0},
    }
    source = dataclasses.replace(plan("source", T0), plan_json=json.dumps(source_plan))
    copy = copied_plan(source, {"name": "ops"}, "copy", T0 + timedelta(seconds=1))
    expected = {
        **source_plan,
        "id": "copy",
        "created_at": "2026-01-01T00:00:01Z",
        "replanned_from": None,
        "request": {"name": "ops"},
        "timings": {"queue_ms": 0.0, "solve_ms": 0.0, "total_ms": 0.0},
    }
    assert copy == expected
    assert json.loads(_dumps(copy)) == expected
