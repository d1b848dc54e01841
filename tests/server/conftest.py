"""Fixtures of the server's tests: a real PostgreSQL server, and a fresh store of each kind.

The service fixtures (``service``, ``make_server``, ``client``, ``http``) are the
whole suite's, in tests/conftest.py.
"""

from __future__ import annotations

import pytest

from server.store import PlanStore, SqlitePlanStore


@pytest.fixture(scope="session")
def pg_cluster():
    """A real PostgreSQL server for the session (tests/pg_cluster.py); fails if none installed."""
    from pg_cluster import ClusterMissing, PgCluster

    try:
        cluster = PgCluster()
    except ClusterMissing as exc:
        pytest.fail(str(exc), pytrace=False)
    try:
        cluster.init().start()
        yield cluster
    finally:
        cluster.destroy()


@pytest.fixture
def pg_url(pg_cluster) -> str:
    """The URL of a fresh, empty database on the session's PostgreSQL server."""
    return pg_cluster.create_database()


@pytest.fixture(params=["sqlite", "postgres"])
def store(request, tmp_path):
    """A fresh, empty store of each kind (PostgreSQL: a new database on the test server)."""
    if request.param == "sqlite":
        opened: PlanStore = SqlitePlanStore(tmp_path / "plans.sqlite3")
    else:
        from server.store.postgres.store import PostgresPlanStore

        opened = PostgresPlanStore(request.getfixturevalue("pg_url"))
    yield opened
    opened.close()
