"""Stored DEMs in both stores: round trip, pages, deletes, and the migrations that add them.

The ``store`` fixture runs each test on SQLite and on PostgreSQL. The migrations
upgrade a database of the schema before DEMs (SQLite version 4, PostgreSQL version
3) with plans in it: every plan survives and DEMs are kept from then on.
"""

from __future__ import annotations

import json
import sqlite3
from datetime import timedelta

import psycopg
from made_up_records import T0, plan, sqlite_at_version

from server.store import SqlitePlanStore, TerrainRecord
from server.store.postgres.schema import MIGRATIONS, SCHEMA_VERSION
from server.store.postgres.store import PostgresPlanStore
from server.store.rows import SQLITE, plan_insert
from server.store.sqlite import store as sqlite_store


def terrain(terrain_id: str, offset_s: int = 0, size: int = 3000) -> TerrainRecord:
    """A DEM record: metadata and a file that are padding (the store does not read them)."""
    created = T0 + timedelta(seconds=offset_s)
    tiff = bytes(range(256)) * (size // 256) + terrain_id.encode()
    return TerrainRecord(terrain_id, created, json.dumps({"id": terrain_id}), tiff)


def test_a_dem_is_kept_whole_listed_newest_first_and_deleted(store):
    for offset, name in enumerate(["a", "b", "c"]):
        store.put_terrain(terrain(name, offset))
    store.put(plan("p", T0))  # plans and DEMs do not mix
    assert store.count_terrains() == 3 and store.count() == 1
    found = store.get_terrain("b")
    assert found == TerrainRecord("b", T0 + timedelta(seconds=1), json.dumps({"id": "b"}))
    assert found.tiff is None  # a look-up leaves the file
    assert store.terrain_file("b") == terrain("b", 1).tiff
    assert [t.id for t in store.list_terrains(limit=10)] == ["c", "b", "a"]
    first = store.list_terrains(limit=2)
    rest = store.list_terrains(limit=2, before=(first[-1].created_at, first[-1].id))
    assert [t.id for t in first + rest] == ["c", "b", "a"]
    assert store.delete_terrain("b") and not store.delete_terrain("b")
    assert store.get_terrain("b") is None and store.terrain_file("b") is None
    assert store.count_terrains() == 2 and store.get("p") is not None


def test_a_large_file_round_trips_byte_for_byte(store):
    record = terrain("big", size=8 * 2**20)
    store.put_terrain(record)
    assert store.terrain_file("big") == record.tiff


def _version_4_file(path) -> None:
    """A plan store as firedrop wrote it before DEMs (schema 4), with one plan."""
    db = sqlite_at_version(path, 4)
    db.execute(*plan_insert(SQLITE, plan("v4", T0), 1))
    db.execute("UPDATE store_sequence SET last_seq = 1")
    db.close()


def test_sqlite_version_4_upgrades_keeps_its_plans_and_keeps_dems(tmp_path):
    path = tmp_path / "plans.sqlite3"
    _version_4_file(path)
    store = SqlitePlanStore(path)
    try:
        assert [r.id for r in store.list(limit=10)] == ["v4"] and store.count_terrains() == 0
        store.put_terrain(terrain("t"))
        assert store.terrain_file("t") == terrain("t").tiff and store.integrity() == "ok"
    finally:
        store.close()
    db = sqlite3.connect(path)
    assert db.execute("PRAGMA user_version").fetchone()[0] == sqlite_store.SCHEMA_VERSION >= 5
    db.close()


def test_postgres_version_3_upgrades_keeps_its_plans_and_keeps_dems(pg_url):
    with psycopg.connect(pg_url, autocommit=True) as db:
        db.execute(
            "CREATE TABLE firedrop_migrations (version integer PRIMARY KEY, "
            "applied_at timestamptz NOT NULL DEFAULT now())"
        )
        for version, step in enumerate(MIGRATIONS[:3], 1):
            db.execute(step.encode())
            db.execute("INSERT INTO firedrop_migrations (version) VALUES (%s)", (version,))
        db.execute(
            "INSERT INTO plans (id, created_at, status, release_model, wall_ms, queue_ms, "
            "solve_ms, total_ms, plan_json, seq) VALUES "
            "('v3', %s, 'optimal', 'immediate', 1, 0, 1, 1, '{}', 1)",
            (T0,),
        )
        db.execute("UPDATE store_sequence SET last_seq = 1")
    store = PostgresPlanStore(pg_url)
    try:
        assert [r.id for r in store.list(limit=10)] == ["v3"] and store.count_terrains() == 0
        store.put_terrain(terrain("t"))
        assert store.terrain_file("t") == terrain("t").tiff
    finally:
        store.close()
    with psycopg.connect(pg_url) as db:
        versions = [r[0] for r in db.execute("SELECT version FROM firedrop_migrations ORDER BY 1")]
    assert versions == list(range(1, SCHEMA_VERSION + 1)) and SCHEMA_VERSION >= 4
