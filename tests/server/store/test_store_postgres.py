"""What only the PostgreSQL store does: replicas at once, leases, migrations, a lost database.

Against the session's real PostgreSQL server (tests/pg_cluster.py); the test
of a database restart starts a server of its own, to stop it.
"""

from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor

import psycopg
import pytest
from made_up_records import T0, job, plan
from pg_cluster import PgCluster
from service_harness import free_port

from server.core.config import Settings
from server.store import StoreUnavailable
from server.store.factory import describe_store, open_store
from server.store.postgres.schema import SCHEMA_VERSION
from server.store.postgres.store import PostgresPlanStore


def test_a_live_lease_is_not_taken_and_claimers_never_share_a_job(pg_url):
    stores = [PostgresPlanStore(pg_url, pool_size=2) for _ in range(3)]
    try:
        stores[0].add_job(job("held"), "replica-0", lease_s=60.0)
        assert stores[1].claim_jobs("replica-1", 60.0, limit=10) == []
        for i in range(30):
            stores[0].add_job(job(f"q{i:02d}"), "gone", lease_s=0.0)

        def drain(n: int) -> list[str]:
            taken: list[str] = []
            while batch := stores[n].claim_jobs(f"replica-{n}", 60.0, limit=2):
                taken += [j.id for j in batch]
            return taken

        with ThreadPoolExecutor(3) as threads:
            claimed = [j for part in threads.map(drain, range(3)) for j in part]
        assert sorted(claimed) == [f"q{i:02d}" for i in range(30)]  # each once, none lost
    finally:
        for store in stores:
            store.close()


def test_concurrent_replicas_store_in_seq_order_a_poller_misses_nothing(pg_url):
    writers = [PostgresPlanStore(pg_url, pool_size=2) for _ in range(2)]
    poller = PostgresPlanStore(pg_url, pool_size=1)
    seen: list[str] = []
    done = threading.Event()

    def poll() -> None:
        after = 0
        while True:
            finished = done.is_set()
            for record in poller.list(limit=7, stored_after=after):
                seen.append(record.id)
                after = record.seq
            if finished:
                break

    reader = threading.Thread(target=poll)
    reader.start()
    with ThreadPoolExecutor(4) as threads:
        list(threads.map(lambda i: writers[i % 2].put(plan(f"c{i:03d}", T0)), range(60)))
    done.set()
    reader.join(30)
    assert sorted(seen) == [f"c{i:03d}" for i in range(60)] and len(set(seen)) == 60
    for store in (*writers, poller):
        store.close()


def test_replicas_starting_at_once_migrate_once(pg_url):
    with ThreadPoolExecutor(4) as threads:
        stores = list(threads.map(lambda _: PostgresPlanStore(pg_url, pool_size=1), range(4)))
    with psycopg.connect(pg_url) as db:
        versions = [r[0] for r in db.execute("SELECT version FROM firedrop_migrations ORDER BY 1")]
        db.execute("INSERT INTO firedrop_migrations (version) VALUES (%s)", (SCHEMA_VERSION + 1,))
    assert versions == list(range(1, SCHEMA_VERSION + 1))
    for store in stores:
        store.close()
    with pytest.raises(StoreUnavailable, match="newer firedrop.*upgrade this service"):
        PostgresPlanStore(pg_url)


def test_an_unreachable_database_is_a_sentence_without_the_password():
    url = f"postgresql://firedrop:s3cret-pw@127.0.0.1:{free_port()}/plans"
    with pytest.raises(StoreUnavailable) as error:
        PostgresPlanStore(url)
    message = str(error.value)
    assert "s3cret-pw" not in message and "FIREDROP_DATABASE_URL" in message
    assert "firedrop@127.0.0.1" in message
    settings = Settings(database_url=url)
    assert "s3cret-pw" not in describe_store(settings)
    assert describe_store(settings).startswith("PostgreSQL firedrop@127.0.0.1:")


def test_open_store_picks_postgres_from_the_url(pg_url, tmp_path):
    store = open_store(Settings(database_url=pg_url, data_dir=tmp_path))
    try:
        assert isinstance(store, PostgresPlanStore)
        store.put(plan("by-url", T0))
        assert store.count() == 1
    finally:
        store.close()
    assert not (tmp_path / "plans.sqlite3").exists()  # no SQLite file beside it


def test_a_database_restart_is_503_meanwhile_and_then_works_again():
    cluster = PgCluster().init().start()
    try:
        url = cluster.create_database()
        store = PostgresPlanStore(url, pool_size=2)
        store.put(plan("before", T0))
        cluster.stop()
        with pytest.raises(StoreUnavailable, match="cannot be reached.*FIREDROP_DATABASE_URL"):
            store.put(plan("during", T0))
        assert store.health() == "unavailable"
        with pytest.raises(StoreUnavailable):
            store.get("before")
        cluster.start()
        store.put(plan("after", T0))
        assert store.health() == "ok"
        assert {r.id for r in store.list(limit=10)} == {"before", "after"}
        store.close()
    finally:
        cluster.destroy()
