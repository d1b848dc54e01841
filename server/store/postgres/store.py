"""``PostgresPlanStore``: plans and jobs in one PostgreSQL database, shared by replicas.

Chosen by ``FIREDROP_DATABASE_URL``. psycopg 3 behind a ``psycopg_pool``
connection pool (each checkout checked, so a restarted database is used again
at once); the schema is versioned (``postgres_schema``). The semantics are the
SQLite store's: ``seq`` numbers plans in commit order, listings page by
``(created_at, id)`` or sync by ``seq``, and errors become ``StoreFull``,
``StoreReadOnly`` or ``StoreUnavailable`` in an operator's words: no URL with
its password and no driver text reach a client, the log has those.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import psycopg
from psycopg.conninfo import conninfo_to_dict
from psycopg_pool import ConnectionPool

from server.store.base import (
    PlanRecord,
    StoreError,
    StoreFull,
    StoreHealth,
    StoreReadOnly,
    StoreUnavailable,
    health_of,
)
from server.store.flights import FlightRows, flight_deletes
from server.store.postgres.jobs import PostgresJobQueue
from server.store.postgres.schema import migrate
from server.store.reads import PlanReads
from server.store.rows import POSTGRES, insert_plan
from server.store.sorties import SortieRows
from server.store.terrains import TerrainReads, TerrainRecord, terrain_insert

log = logging.getLogger("firedrop.store")

CONNECT_TIMEOUT_S = 3
"""How long one connection attempt may take: an unreachable database answers 503 this soon."""

POOL_SIZE = 8
"""Connections a replica keeps at most: the thread pool's store calls and the job loop."""

HEALTH_EVERY_S = 2.0
"""How often a watcher thread asks the database whether it takes writes (health, /readyz)."""


def where_of(url: str) -> str:
    """``user@host:port/db`` of a connection URL: the password is never shown."""
    try:
        parts = conninfo_to_dict(url)
    except psycopg.ProgrammingError:
        return "(an unreadable FIREDROP_DATABASE_URL)"
    user = f"{parts['user']}@" if parts.get("user") else ""
    port = f":{parts['port']}" if parts.get("port") else ""
    return f"{user}{parts.get('host', 'localhost')}{port}/{parts.get('dbname', '')}"


def classify(exc: psycopg.Error, where: str) -> StoreError:
    """PostgreSQL's failure as the store's error, in an operator's words."""
    state = getattr(exc, "sqlstate", None)
    if state == "53100":  # disk_full
        return StoreFull(
            "the PostgreSQL plan store is full (its server's disk); nothing was stored and "
            "no stored plan was lost. Stored plans can still be read and deleted: DELETE "
            "/v1/plans/{id} old plans, or give the database server more disk"
        )
    if state == "25006":  # read_only_sql_transaction: a standby, or read-only by setting
        return StoreReadOnly(
            "the PostgreSQL plan store is read-only (a standby, or default_transaction_read_only);"
            " nothing was stored. Stored plans can still be read. Point FIREDROP_DATABASE_URL "
            "at the primary"
        )
    if isinstance(exc, psycopg.OperationalError | psycopg.InterfaceError) and state is None:
        log.warning("plan store %s unreachable: %s", where, exc)
        return StoreUnavailable(
            f"the PostgreSQL plan store ({where}) cannot be reached; nothing was stored. "
            "Try again; if it repeats, check that the database runs and that "
            "FIREDROP_DATABASE_URL points at it"
        )
    log.error("plan store %s failed: %s", where, exc)
    return StoreUnavailable(
        "the PostgreSQL plan store failed (the service log says how); try again, and check "
        "the database if it repeats"
    )


class PostgresPlanStore(PostgresJobQueue, PlanReads, TerrainReads, SortieRows, FlightRows):
    """Implements ``PlanStore`` on PostgreSQL. Thread-safe: each call takes a pooled connection.

    Raises ``StoreUnavailable`` at once if the database cannot be reached or
    migrated, with the sentence an operator needs.
    """

    _dialect = POSTGRES
    _guarded_insert = False  # The flights' foreign key finds the plan.

    def __init__(self, url: str, pool_size: int = POOL_SIZE):
        self.where = where_of(url)
        self._health: StoreHealth = "ok"
        self._pool = ConnectionPool(
            url,
            min_size=1,
            max_size=pool_size,
            open=False,
            timeout=CONNECT_TIMEOUT_S,
            check=ConnectionPool.check_connection,
            kwargs={"autocommit": True, "connect_timeout": CONNECT_TIMEOUT_S},
            name="firedrop-store",
        )
        try:
            # One plain connection first: a refused one fails at once, not after the
            # pool's timeout, and the schema is in place before any request.
            with psycopg.connect(url, autocommit=True, connect_timeout=CONNECT_TIMEOUT_S) as db:
                found = migrate(db)
            self._pool.open(wait=True, timeout=CONNECT_TIMEOUT_S + 1)
        except (psycopg.Error, StoreError) as exc:
            self._pool.close()
            if isinstance(exc, StoreError):
                raise
            classify(exc, self.where)  # Logs the driver's text.
            raise StoreUnavailable(
                f"cannot open the PostgreSQL plan store ({self.where}): the database does not "
                "answer or refused the connection. Start it, or fix FIREDROP_DATABASE_URL"
            ) from None
        if found == 0:
            log.info("plan store %s: schema created", self.where)
        self._stop = threading.Event()
        self._watcher = threading.Thread(target=self._watch, name="store-health", daemon=True)
        self._watcher.start()

    @contextmanager
    def _connection(self, write: bool = False) -> Iterator[psycopg.Connection[Any]]:
        """A pooled connection; a database failure inside becomes a ``StoreError``."""
        try:
            with self._pool.connection() as db:
                yield db
        except psycopg.Error as exc:
            error = classify(exc, self.where)
            self._health = health_of(error)
            raise error from None
        # A read proves the database is reachable; only a write proves it takes writes.
        if write or self._health == "unavailable":
            self._health = "ok"

    def _watch(self) -> None:
        """Keep ``health`` current without a round trip in each request."""
        while not self._stop.wait(HEALTH_EVERY_S):
            try:
                with self._connection() as db:
                    row = db.execute("SELECT current_setting('transaction_read_only')").fetchone()
                if row and row[0] == "on":
                    self._health = "read_only"
                elif self._health == "read_only":
                    self._health = "ok"
            except StoreError:
                pass  # _connection set the health.

    # PlanStore; its reads of plans are PlanReads'.

    def put(self, record: PlanRecord) -> None:
        with self._connection(write=True) as db, db.transaction():
            insert_plan(db.execute, POSTGRES, record)

    def _read(self, sql: str, args: tuple[Any, ...]) -> list[tuple[Any, ...]]:
        """The rows of one query on a pooled connection."""
        with self._connection() as db:
            return db.execute(sql.encode(), args).fetchall()

    def delete(self, plan_id: str) -> bool:
        """Delete a plan and its flights, in one transaction."""
        with self._connection(write=True) as db, db.transaction():
            for sql in flight_deletes(POSTGRES):
                cursor = db.execute(sql.encode(), (plan_id,))
        return cursor.rowcount > 0

    # TerrainStore; its reads are TerrainReads'.

    def put_terrain(self, record: TerrainRecord) -> None:
        sql, values = terrain_insert(POSTGRES, record)
        with self._connection(write=True) as db:
            db.execute(sql.encode(), values)

    def delete_terrain(self, terrain_id: str) -> bool:
        with self._connection(write=True) as db:
            cursor = db.execute("DELETE FROM terrains WHERE id = %s", (terrain_id,))
        return cursor.rowcount > 0

    # SortieStore; its SQL is SortieRows'.

    def _sortie_write(self, sql: str, args: tuple[Any, ...]) -> int:
        with self._connection(write=True) as db:
            return db.execute(sql.encode(), args).rowcount

    # FlightStore; its SQL is FlightRows'.

    def _flight_write(self, sql: str, args: tuple[Any, ...], size: int) -> int:
        with self._connection(write=True) as db:
            try:
                return db.execute(sql.encode(), args).rowcount
            except psycopg.errors.ForeignKeyViolation:
                return 0  # No plan of that id: never made, or just deleted.

    def health(self) -> StoreHealth:
        return self._health

    def close(self) -> None:
        self._stop.set()
        self._pool.close()
