"""``SqlitePlanStore``: plans in one SQLite file, WAL mode, committed before any answer.

Why these settings: WAL lets listings read while a plan is written;
``synchronous=FULL`` makes each commit durable across a killed process and a
power cut, which matters more here than the millisecond it costs (a solve
takes far longer). A read-only file or a full disk never corrupts the file:
SQLite rolls the transaction back, and the error becomes ``StoreReadOnly`` or
``StoreFull`` for the service to answer with 503 or 507.
"""

from __future__ import annotations

import logging
import os
import sqlite3
import threading
from collections.abc import Callable
from pathlib import Path
from urllib.parse import quote

from server.store.base import (
    PlanRecord,
    StoreError,
    StoreFull,
    StoreHealth,
    StoreReadOnly,
    StoreUnavailable,
    health_of,
)
from server.store.dir_lock import DataDirLock
from server.store.flights import SQLITE_FLIGHTS, FlightRows, flight_deletes
from server.store.reads import PlanReads
from server.store.rows import SQLITE, insert_plan
from server.store.sorties import SQLITE_SORTIES, SortieRows
from server.store.sqlite.jobs import JOBS_SCHEMA, SqliteJobQueue, T
from server.store.sqlite.room import (
    PLAN_BYTES,
    RESERVE_BYTES,
    SHORT_DISK_BYTES,
    WRITE_SLACK_BYTES,
    Reserve,
    checkpoint,
    configure,
    disk_free,
    freed_bytes,
    full_error,
)
from server.store.terrains import TerrainReads, TerrainRecord, terrain_insert

log = logging.getLogger("firedrop.store")

SCHEMA_VERSION = 7
"""1: the plans; 2: ``seq``, the order plans were stored in (listings a poller syncs from);
3: the accepted jobs (``sqlite_jobs``); 4: ``request_key`` and ``reused_from``, plans
answered again from the store (``server.request_key``); 5: the stored DEMs
(``server.store.terrains``); 6: the sorties (``server.store.sorties``); 7: the flights
(``server.store.flights``)."""

_SCHEMA = """
CREATE TABLE IF NOT EXISTS plans (
    id              TEXT PRIMARY KEY,
    created_us      INTEGER NOT NULL,
    status          TEXT NOT NULL,
    reason          TEXT,
    heading_deg     REAL,
    miss_distance_m REAL,
    release_model   TEXT NOT NULL,
    wall_ms         REAL NOT NULL,
    queue_ms        REAL NOT NULL,
    solve_ms        REAL NOT NULL,
    total_ms        REAL NOT NULL,
    replanned_from  TEXT,
    plan_json       TEXT NOT NULL
);
CREATE INDEX IF NOT EXISTS plans_newest ON plans (created_us DESC, id DESC);
CREATE INDEX IF NOT EXISTS plans_status ON plans (status, created_us DESC);
"""

# Version 1 -> 2: each plan numbered in the order it was stored; the counter never goes back.
_MIGRATE_2 = """
ALTER TABLE plans ADD COLUMN seq INTEGER;
UPDATE plans SET seq = rowid;
CREATE UNIQUE INDEX plans_seq ON plans (seq);
CREATE TABLE store_sequence (last_seq INTEGER NOT NULL);
INSERT INTO store_sequence SELECT coalesce(max(seq), 0) FROM plans;
"""

# Version 3 -> 4: the key a plan answers identical requests under (NULL: never again; every
# plan stored before had no key, so none of them is reused) and the solve an answer reused.
# The index holds keyed plans only, newest last: a look-up is one index probe.
_MIGRATE_4 = """
ALTER TABLE plans ADD COLUMN request_key TEXT;
ALTER TABLE plans ADD COLUMN reused_from TEXT;
CREATE INDEX plans_request_key ON plans (request_key, seq) WHERE request_key IS NOT NULL;
"""

# Version 4 -> 5: the DEMs uploaded to POST /v1/terrains, the file last in the row (its
# pages are read only when the file is asked for).
_MIGRATE_5 = """
CREATE TABLE terrains (
    id            TEXT PRIMARY KEY,
    created_us    INTEGER NOT NULL,
    metadata_json TEXT NOT NULL,
    tiff          BLOB NOT NULL
);
CREATE INDEX terrains_newest ON terrains (created_us DESC, id DESC);
"""

# Listings read the sequence as rowid in a version-1 store that could not be migrated
# (read-only or full): nothing is stored there, so rowid order is store order.
_SEQ = {1: "rowid", 2: "seq", 3: "seq", 4: "seq", 5: "seq", 6: "seq", 7: "seq"}
_MIGRATIONS = {
    1: _SCHEMA,
    2: _MIGRATE_2,
    3: JOBS_SCHEMA,
    4: _MIGRATE_4,
    5: _MIGRATE_5,
    6: SQLITE_SORTIES,  # Version 5 -> 6: the sorties.
    7: SQLITE_FLIGHTS,  # Version 6 -> 7: the flights of plans.
}


def _classify(exc: sqlite3.Error, path: Path) -> StoreError:
    """Map SQLite's error codes to the store's errors, in an operator's words.

    The answer names the setting to change, never the file or SQLite's text:
    those go to the log.
    """
    code = getattr(exc, "sqlite_errorcode", None)
    primary = code & 0xFF if isinstance(code, int) else None
    text = str(exc).lower()
    if primary == sqlite3.SQLITE_READONLY or "readonly" in text:
        return StoreReadOnly(
            "the plan store is read-only; nothing was stored. Stored plans can still be read. "
            "Make the data directory writable (FIREDROP_DATA_DIR) and restart the service"
        )
    if primary == sqlite3.SQLITE_FULL or "full" in text:
        return StoreFull(
            "the plan store is full (its disk, or FIREDROP_STORE_MAX_BYTES); nothing was "
            "stored and no stored plan was lost. Stored plans can still be read and deleted: "
            "DELETE /v1/plans/{id} old plans, free space on the data directory's disk or "
            "raise FIREDROP_STORE_MAX_BYTES"
        )
    log.error("plan store %s failed: %s", path, exc)
    return StoreUnavailable(
        "the plan store failed (the service log says how); try again, and check the data "
        "directory (FIREDROP_DATA_DIR) if it repeats"
    )


def _size(path: Path) -> int:
    try:
        return path.stat().st_size
    except OSError:
        return 0


def _read_only_mount(directory: Path) -> bool:
    """True if the directory cannot be written: a read-only mount, or no write permission."""
    try:
        if os.statvfs(directory).f_flag & os.ST_RDONLY:
            return True
    except OSError:
        return False
    return not os.access(directory, os.W_OK)


class SqlitePlanStore(SqliteJobQueue, PlanReads, TerrainReads, SortieRows, FlightRows):
    """Implements ``PlanStore`` on SQLite. Thread-safe: one connection behind a lock.

    Degraded states keep every stored plan readable: a read-only file or mount
    opens read-only (health ``read_only``); a full disk gives up the reserve
    file (``server.store.sqlite.room``) so that deletes and a restart still work, and
    opens read-only if even that is not enough (health ``full``).
    """

    _dialect = SQLITE
    _one_replica = True

    def __init__(self, path: Path, max_bytes: int | None = None, exclusive: bool = False):
        self.path = Path(path)
        self._max_bytes = max_bytes
        self._lock = threading.Lock()
        self._health: StoreHealth = "ok"
        self._writable = True
        self._version = SCHEMA_VERSION
        self._reserve = Reserve(self.path.with_name(self.path.name + "-reserve"))
        self._freed = 0  # bytes on the free list, as of the last write
        self._plan_bytes = PLAN_BYTES  # the last plan's, for what the next one needs
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise StoreUnavailable(
                f"cannot create the data directory {self.path.parent}: {exc.strerror}; "
                "set FIREDROP_DATA_DIR to a writable directory"
            ) from None
        # A service holds its directory (``exclusive``); a test or a tool reading it does not.
        self._dir_lock = (
            DataDirLock(self.path.with_name(self.path.name + ".lock")) if exclusive else None
        )
        try:
            self._db = self._open_writable(max_bytes)
        except sqlite3.Error as exc:
            try:
                self._db = self._open_degraded(exc, max_bytes)
            except StoreError:
                if self._dir_lock is not None:
                    self._dir_lock.release()
                raise
        if self._health == "ok":
            self._reserve.make()
        self._freed = self._count_freed()

    def _open_degraded(self, exc: sqlite3.Error, max_bytes: int | None) -> sqlite3.Connection:
        """The connection when the writable open failed: after the reserve, or read-only."""
        code = getattr(exc, "sqlite_errorcode", 0) & 0xFF
        if code == sqlite3.SQLITE_IOERR and disk_free(self.path.parent) < SHORT_DISK_BYTES:
            # WAL mode creates its -shm file on opening: on a full disk that fails as I/O.
            exc = sqlite3.OperationalError("database or disk is full")
        error = _classify(exc, self.path)
        if code == sqlite3.SQLITE_CANTOPEN and _read_only_mount(self.path.parent):
            error = _classify(sqlite3.OperationalError("readonly"), self.path)
        if isinstance(error, StoreFull) and self._reserve.release():
            try:
                db = self._open_writable(max_bytes)
            except sqlite3.Error:
                pass
            else:
                self._health = "full"
                log.warning("plan store %s: %s", self.path, error)
                return db
        if not isinstance(error, StoreReadOnly | StoreFull):
            raise error from None
        # The plans are still there to read; writes say why not.
        log.warning("plan store %s: %s", self.path, error)
        self._writable = False
        self._health = "read_only" if isinstance(error, StoreReadOnly) else "full"
        return self._open_read_only()

    def _open_writable(self, max_bytes: int | None) -> sqlite3.Connection:
        db = sqlite3.connect(self.path, timeout=10.0, isolation_level=None, check_same_thread=False)
        try:
            db.execute("PRAGMA busy_timeout = 10000")
            self._open(db, max_bytes)
        except BaseException:
            db.close()
            raise
        return db

    def _open_read_only(self) -> sqlite3.Connection:
        """Open for reading only, when the file or its directory cannot be written.

        WAL mode needs a writable ``-shm`` beside the file. Without a ``-wal``
        file every committed plan is in the main file, so ``immutable=1``
        reads it exactly; with one, SQLite can read both if they exist.
        """
        wal = self.path.with_name(self.path.name + "-wal")
        # An empty WAL (a writable open that failed on a full disk leaves one) holds nothing.
        query = "mode=ro" if _size(wal) else "mode=ro&immutable=1"
        try:
            db = sqlite3.connect(
                f"file:{quote(str(self.path.resolve()))}?{query}",
                uri=True,
                timeout=10.0,
                isolation_level=None,
                check_same_thread=False,
            )
            db.execute("SELECT count(*) FROM plans").fetchone()
            self._version = db.execute("PRAGMA user_version").fetchone()[0]
        except sqlite3.Error as exc:
            log.error("plan store %s cannot be read: %s", self.path, exc)
            raise StoreUnavailable(
                "the plan store cannot be written and cannot be read either; check the "
                "data directory (FIREDROP_DATA_DIR) and its file plans.sqlite3"
            ) from None
        return db

    def _open(self, db: sqlite3.Connection, max_bytes: int | None) -> None:
        version = db.execute("PRAGMA user_version").fetchone()[0]
        if version > SCHEMA_VERSION:
            raise StoreUnavailable(
                f"the plan store {self.path} was written by a newer firedrop (schema "
                f"{version} > {SCHEMA_VERSION}); upgrade this service"
            )
        mode = db.execute("PRAGMA journal_mode = WAL").fetchone()[0]
        if str(mode).lower() != "wal":
            log.warning("plan store %s runs in %s mode, not WAL", self.path, mode)
        db.execute("PRAGMA synchronous = FULL")
        configure(db)
        if max_bytes:
            page = db.execute("PRAGMA page_size").fetchone()[0]
            db.execute(f"PRAGMA max_page_count = {max(16, max_bytes // page)}")
        # Only an older file is written to here: a restart on a full disk must not write.
        if version < SCHEMA_VERSION:
            steps = "".join(_MIGRATIONS[v] for v in range(version + 1, SCHEMA_VERSION + 1))
            db.executescript(f"BEGIN; {steps} PRAGMA user_version = {SCHEMA_VERSION}; COMMIT;")

    # PlanStore; its reads of plans are PlanReads'.

    def put(self, record: PlanRecord) -> None:
        self._transaction(
            lambda: insert_plan(self._db.execute, SQLITE, record), len(record.plan_json)
        )

    def _transaction(self, body: Callable[[], T], size: int = 0, what: str = "plan") -> T:
        if what == "plan":
            self._plan_bytes = size or self._plan_bytes
        else:  # A DEM's size says nothing of the next plan's.
            size = size or self._plan_bytes

        def run() -> T:
            self._db.execute("BEGIN IMMEDIATE")
            try:
                result = body()
                self._db.execute("COMMIT")
            except sqlite3.Error:
                self._rollback()
                raise
            return result

        return self._with_room(run, size + WRITE_SLACK_BYTES, frees=False, what=what)

    def _write(self, sql: str, args: tuple, for_plan: bool = False) -> tuple[int, list[tuple]]:
        def run() -> tuple[int, list[tuple]]:
            cursor = self._db.execute(sql, args)
            return cursor.rowcount, cursor.fetchall()

        needed = (self._plan_bytes if for_plan else 0) + WRITE_SLACK_BYTES
        return self._with_room(run, needed, frees=False)

    def _with_room(self, run: Callable[[], T], needed: int, frees: bool, what: str = "plan") -> T:
        """``run`` one write under the lock (see :meth:`_run_with_reserve`); then the WAL
        is kept short and the reserve set aside again. ``what`` it stores (a plan, a DEM)
        words the 507."""
        with self._lock:
            self._require_writable()
            try:
                result = self._run_with_reserve(run, needed, frees, what)
            except StoreError as error:
                self._health = health_of(error)
                raise
            self._after_write()
            return result

    def _run_with_reserve(
        self, run: Callable[[], T], needed: int, frees: bool, what: str = "plan"
    ) -> T:
        """``run``; on a full disk once more with the reserve's room when it ``frees``
        pages (a delete) or the free list holds the write's own bytes (``needed`` less the
        slack: a write into deleted rows' pages, which the file has room for once its WAL is
        checkpointed) and its WAL frames fit in the reserve. A write the reserve cannot hold
        (a DEM larger than it) does not spend it, so that deletes still can."""
        for borrowing in (False, True):
            try:
                return run()
            except sqlite3.Error as exc:
                error = _classify(exc, self.path)
            if not isinstance(error, StoreFull):
                raise error
            fits = self._freed + WRITE_SLACK_BYTES >= needed and needed <= RESERVE_BYTES + (
                disk_free(self.path.parent)
            )
            may_borrow = not borrowing and (frees or fits)
            if not (may_borrow and self._reserve.release()):
                break
        raise full_error(needed, self._free_bytes(), self._freed, what)

    def _free_bytes(self) -> int:
        """What the file may still grow by: its disk's free space, within the quota."""
        free = disk_free(self.path.parent)
        if self._max_bytes:
            free = min(free, max(0, self._max_bytes - _size(self.path)))
        return free

    def _after_write(self) -> None:
        """The WAL into the file (its space back when the disk is short), the reserve set
        aside again, the free list counted, healthy again."""
        short = disk_free(self.path.parent) < SHORT_DISK_BYTES or not self._reserve.held()
        if short:
            checkpoint(self._db, truncate=True)
        self._freed = self._count_freed()
        self._recovered()

    def _count_freed(self) -> int:
        try:
            return freed_bytes(self._db)
        except sqlite3.Error:
            return 0

    def _read(self, sql: str, args: tuple) -> list[tuple]:
        with self._lock:
            try:
                return self._db.execute(sql, args).fetchall()
            except sqlite3.Error as exc:
                raise _classify(exc, self.path) from None

    def _seq_column(self) -> str:
        return _SEQ[self._version]

    def _keyed(self) -> bool:
        return self._version >= 4  # A read-only store from before version 4 has no keys.

    def delete(self, plan_id: str) -> bool:
        """Delete a plan and its flights, in one transaction."""
        if not self._has_flights():
            return self._delete_row("plans", plan_id)

        def run() -> int:
            self._db.execute("BEGIN IMMEDIATE")
            try:
                for sql in flight_deletes(SQLITE):
                    deleted = self._db.execute(sql, (plan_id,)).rowcount
                self._db.execute("COMMIT")
            except sqlite3.Error:
                self._rollback()
                raise
            return deleted

        # A delete writes to the WAL first: on a full disk the reserve makes room.
        return self._with_room(run, WRITE_SLACK_BYTES, frees=True) > 0

    # TerrainStore; its reads are TerrainReads'.

    def put_terrain(self, record: TerrainRecord) -> None:
        size = len(record.tiff or b"") + len(record.metadata_json)
        self._transaction(
            lambda: self._db.execute(*terrain_insert(SQLITE, record)), size, what="DEM"
        )

    def delete_terrain(self, terrain_id: str) -> bool:
        return self._delete_row("terrains", terrain_id)

    def _has_terrains(self) -> bool:
        return self._version >= 5  # A read-only store from before version 5 has none.

    # SortieStore; its SQL is SortieRows'.

    def _sortie_write(self, sql: str, args: tuple) -> int:
        return self._write(sql, args)[0]

    # FlightStore; its SQL is FlightRows'.

    def _flight_write(self, sql: str, args: tuple, size: int) -> int:
        def run() -> int:
            return self._db.execute(sql, args).rowcount

        return self._with_room(run, size + WRITE_SLACK_BYTES, frees=False)

    def _has_flights(self) -> bool:
        return self._version >= 7  # A read-only store from before version 7 has none.

    def _delete_row(self, table: str, row_id: str) -> bool:
        """Delete one plan or job by id, on a full disk too (``table`` is ours, never input)."""
        sql = f"DELETE FROM {table} WHERE id = ?"

        def run() -> int:
            return self._db.execute(sql, (row_id,)).rowcount

        # A delete writes to the WAL first: on a full disk the reserve makes room.
        return self._with_room(run, WRITE_SLACK_BYTES, frees=True) > 0

    def _require_writable(self) -> None:
        if self._writable:
            return
        reason = "readonly" if self._health == "read_only" else "database or disk is full"
        raise _classify(sqlite3.OperationalError(reason), self.path)

    def _recovered(self) -> None:
        """A write went through: healthy again, with the reserve set aside if it fits."""
        self._health = "ok"
        self._reserve.make()

    def health(self) -> StoreHealth:
        """The store's state; "full" also when its disk (within the quota) and its free
        pages together have less room than two plans of the last one's size."""
        room = self._free_bytes() + self._freed
        if self._health == "ok" and room < 2 * self._plan_bytes:
            return "full"
        return self._health

    def integrity(self) -> str:
        """SQLite's own check of the file: ``"ok"`` or the first problems found."""
        with self._lock:
            rows = self._db.execute("PRAGMA integrity_check").fetchall()
        return "; ".join(str(r[0]) for r in rows)

    def close(self) -> None:
        with self._lock:
            try:
                self._db.close()
            except sqlite3.Error:
                pass
            if self._dir_lock is not None:
                self._dir_lock.release()

    def _rollback(self) -> None:
        try:
            self._db.execute("ROLLBACK")
        except sqlite3.Error:
            pass  # No transaction open: SQLite already rolled it back.
