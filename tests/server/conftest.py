"""Fixtures of the service tests: the shared server, extra servers, clients.

``service`` is one real server shared by the whole session (two workers,
API keys on); tests that break a server on purpose start their own with
``make_server``.
"""

from __future__ import annotations

from collections.abc import Iterator

import httpx
import pytest
from service_harness import API_KEY, OTHER_KEY, Server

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
        from server.store.postgres import PostgresPlanStore

        opened = PostgresPlanStore(request.getfixturevalue("pg_url"))
    yield opened
    opened.close()


@pytest.fixture
def make_server(tmp_path) -> Iterator:
    """Factory of extra servers for one test; all of them are cleaned up after it."""
    started: list[Server] = []

    def make(name: str = "data", **kwargs) -> Server:
        server = Server(tmp_path / name, **kwargs)
        started.append(server)
        return server

    yield make
    for server in started:
        server.cleanup()


@pytest.fixture(scope="session")
def service(tmp_path_factory) -> Iterator[Server]:
    """The shared server: two workers, API keys, short deadlines for quick tests."""
    data = tmp_path_factory.mktemp("service") / "data"
    server = Server(
        data,
        env={
            "FIREDROP_WORKERS": "2",
            "FIREDROP_API_KEYS": f"{API_KEY},{OTHER_KEY}",
            "FIREDROP_QUEUE_LIMIT": "6",
            "FIREDROP_MAX_DEADLINE_S": "10",
            "FIREDROP_KILL_GRACE_S": "3",
            "FIREDROP_MAX_NODES_TOTAL": "120",
            "FIREDROP_LOG_LEVEL": "warning",
        },
    ).start()
    try:
        server.wait_ready()
        yield server
    finally:
        server.cleanup()


@pytest.fixture
def client(service) -> Iterator:
    from firedrop.client import FiredropClient

    with FiredropClient(service.url, api_key=API_KEY, timeout=60) as c:
        yield c


@pytest.fixture
def http(service) -> Iterator[httpx.Client]:
    """Raw HTTP to the shared server, with a valid key."""
    with httpx.Client(base_url=service.url, headers={"X-API-Key": API_KEY}, timeout=60) as c:
        yield c
