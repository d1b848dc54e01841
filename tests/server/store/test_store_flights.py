"""Stored flights in both stores: round trip, newest first, only with their plan, deleted
with it, and the migrations that add them.

The ``store`` fixture runs each test on SQLite and on PostgreSQL. The migrations upgrade a
database of the schema before flights (SQLite version 6, PostgreSQL version 5) with a plan
in it: the plan survives and takes flights from then on.
"""

from __future__ import annotations

import json
import sqlite3
from datetime import timedelta

import psycopg
from made_up_records import T0, plan, sqlite_at_version

from server.store import FlightRecord, SqlitePlanStore
from server.store.postgres.schema import MIGRATIONS, SCHEMA_VERSION
from server.store.postgres.store import PostgresPlanStore
from server.store.rows import SQLITE, plan_insert
from server.store.sqlite import store as sqlite_store


def flight(flight_id: str, plan_id: str = "p", offset_s: int = 0) -> FlightRecord:
    """A flight record whose report is padding (the store does not read it)."""
    report = json.dumps({"id": flight_id, "flown": [[0.1 * i, 1.0, 2.0, 3.0] for i in range(500)]})
    created = T0 + timedelta(seconds=offset_s)
    return FlightRecord(flight_id, plan_id, created, "flown", "px4", 0.12, 500, report)


def test_a_flight_round_trips_lists_newest_first_and_goes_with_its_plan(store):
    store.put(plan("p", T0))
    store.put(plan("q", T0))
    for offset, name in enumerate(["a", "b", "c"]):
        assert store.put_flight(flight(name, offset_s=offset))
    assert store.put_flight(flight("z", "q"))
    assert store.get_flight("p", "b") == flight("b", offset_s=1)
    assert store.get_flight("q", "b") is None  # a flight is read under its own plan only
    listed = store.list_flights("p", limit=10)
    assert [f.id for f in listed] == ["c", "b", "a"] and listed[0].report_json is None
    assert listed[0].summary()["predicted_miss_m"] == 0.12
    first = store.list_flights("p", limit=2)
    rest = store.list_flights("p", limit=2, before=(first[-1].created_at, first[-1].id))
    assert [f.id for f in first + rest] == ["c", "b", "a"]
    assert store.delete("p") and not store.delete("p")
    assert store.list_flights("p", limit=10) == [] and store.get_flight("p", "a") is None
    assert [f.id for f in store.list_flights("q", limit=10)] == ["z"]


def test_a_flight_of_no_stored_plan_stores_nothing(store):
    assert not store.put_flight(flight("orphan", "nowhere"))
    store.put(plan("nowhere", T0))
    assert store.list_flights("nowhere", limit=10) == []


def test_sqlite_version_6_upgrades_keeps_its_plans_and_keeps_flights(tmp_path):
    path = tmp_path / "plans.sqlite3"
    db = sqlite_at_version(path, 6)
    db.execute(*plan_insert(SQLITE, plan("p", T0), 1))
    db.execute("UPDATE store_sequence SET last_seq = 1")
    db.close()
    store = SqlitePlanStore(path)
    try:
        assert [r.id for r in store.list(limit=10)] == ["p"]
        assert store.put_flight(flight("f")) and store.get_flight("p", "f") == flight("f")
        assert store.integrity() == "ok"
    finally:
        store.close()
    db = sqlite3.connect(path)
    assert db.execute("PRAGMA user_version").fetchone()[0] == sqlite_store.SCHEMA_VERSION == 7
    db.close()


def test_postgres_version_5_upgrades_keeps_its_plans_and_keeps_flights(pg_url):
    with psycopg.connect(pg_url, autocommit=True) as db:
        db.execute(
            "CREATE TABLE firedrop_migrations (version integer PRIMARY KEY, "
            "applied_at timestamptz NOT NULL DEFAULT now())"
        )
        for version, step in enumerate(MIGRATIONS[:5], 1):
            db.execute(step.encode())
            db.execute("INSERT INTO firedrop_migrations (version) VALUES (%s)", (version,))
        db.execute(
            "INSERT INTO plans (id, created_at, status, release_model, wall_ms, queue_ms, "
            "solve_ms, total_ms, plan_json, seq) VALUES "
            "('p', %s, 'optimal', 'immediate', 1, 0, 1, 1, '{}', 1)",
            (T0,),
        )
        db.execute("UPDATE store_sequence SET last_seq = 1")
    store = PostgresPlanStore(pg_url)
    try:
        assert [r.id for r in store.list(limit=10)] == ["p"]
        assert store.put_flight(flight("f")) and store.get_flight("p", "f") == flight("f")
    finally:
        store.close()
    with psycopg.connect(pg_url) as db:
        versions = [r[0] for r in db.execute("SELECT version FROM firedrop_migrations ORDER BY 1")]
    assert versions == list(range(1, SCHEMA_VERSION + 1)) and SCHEMA_VERSION == 6
