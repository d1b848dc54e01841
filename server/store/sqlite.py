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
import sqlite3
import threading
from datetime import UTC, datetime
from pathlib import Path
from urllib.parse import quote

from server.store.base import (
    PlanRecord,
    StoreError,
    StoreFull,
    StoreHealth,
    StoreReadOnly,
    StoreUnavailable,
)

log = logging.getLogger("firedrop.store")

SCHEMA_VERSION = 1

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

_COLUMNS = (
    "id, created_us, status, reason, heading_deg, miss_distance_m, release_model, "
    "wall_ms, queue_ms, solve_ms, total_ms, replanned_from"
)


def _to_us(moment: datetime) -> int:
    if moment.tzinfo is None:
        moment = moment.replace(tzinfo=UTC)
    return int(round(moment.timestamp() * 1e6))


def _from_us(us: int) -> datetime:
    return datetime.fromtimestamp(us / 1e6, tz=UTC)


def _classify(exc: sqlite3.Error, path: Path) -> StoreError:
    """Map SQLite's error codes to the store's errors, in an operator's words."""
    code = getattr(exc, "sqlite_errorcode", None)
    primary = code & 0xFF if isinstance(code, int) else None
    text = str(exc).lower()
    if primary == sqlite3.SQLITE_READONLY or "readonly" in text:
        return StoreReadOnly(
            f"the plan store {path} is read-only; nothing was stored. Make the data "
            "directory writable (FIREDROP_DATA_DIR) and restart the service"
        )
    if primary == sqlite3.SQLITE_FULL or "full" in text:
        return StoreFull(
            f"the plan store {path} is full (disk or FIREDROP_STORE_MAX_BYTES); nothing was "
            "stored and no stored plan was lost. Free space or delete old plans"
        )
    return StoreUnavailable(f"the plan store {path} failed: {exc}")


class SqlitePlanStore:
    """Implements ``PlanStore`` on SQLite. Thread-safe: one connection behind a lock."""

    def __init__(self, path: Path, max_bytes: int | None = None):
        self.path = Path(path)
        self._lock = threading.Lock()
        self._health: StoreHealth = "ok"
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise StoreUnavailable(
                f"cannot create the data directory {self.path.parent}: {exc.strerror}; "
                "set FIREDROP_DATA_DIR to a writable directory"
            ) from None
        try:
            self._db = sqlite3.connect(
                self.path, timeout=10.0, isolation_level=None, check_same_thread=False
            )
            self._db.execute("PRAGMA busy_timeout = 10000")
            self._open(max_bytes)
        except sqlite3.Error as exc:
            error = _classify(exc, self.path)
            if not isinstance(error, StoreReadOnly):
                raise error from None
            # A read-only store still serves the plans it holds; writes say why not.
            log.warning("%s", error)
            self._db.close()
            self._db = self._open_read_only()
            self._health = "read_only"

    def _open_read_only(self) -> sqlite3.Connection:
        """Open for reading only, when the file or its directory cannot be written.

        WAL mode needs a writable ``-shm`` beside the file. Without a ``-wal``
        file every committed plan is in the main file, so ``immutable=1``
        reads it exactly; with one, SQLite can read both if they exist.
        """
        wal = self.path.with_name(self.path.name + "-wal")
        query = "mode=ro" if wal.exists() else "mode=ro&immutable=1"
        try:
            db = sqlite3.connect(
                f"file:{quote(str(self.path.resolve()))}?{query}",
                uri=True,
                timeout=10.0,
                isolation_level=None,
                check_same_thread=False,
            )
            db.execute("SELECT count(*) FROM plans").fetchone()
        except sqlite3.Error as exc:
            raise StoreUnavailable(
                f"the plan store {self.path} is read-only and cannot be read either: {exc}"
            ) from None
        return db

    def _open(self, max_bytes: int | None) -> None:
        mode = self._db.execute("PRAGMA journal_mode = WAL").fetchone()[0]
        if str(mode).lower() != "wal":
            log.warning("plan store %s runs in %s mode, not WAL", self.path, mode)
        self._db.execute("PRAGMA synchronous = FULL")
        if max_bytes:
            page = self._db.execute("PRAGMA page_size").fetchone()[0]
            self._db.execute(f"PRAGMA max_page_count = {max(16, max_bytes // page)}")
        version = self._db.execute("PRAGMA user_version").fetchone()[0]
        if version > SCHEMA_VERSION:
            raise StoreUnavailable(
                f"the plan store {self.path} was written by a newer firedrop (schema "
                f"{version} > {SCHEMA_VERSION}); upgrade this service"
            )
        self._db.executescript(f"BEGIN; {_SCHEMA} PRAGMA user_version = {SCHEMA_VERSION}; COMMIT;")

    # PlanStore.

    def put(self, record: PlanRecord) -> None:
        row = (
            record.id,
            _to_us(record.created_at),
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
        )
        with self._lock:
            if self._health == "read_only":
                raise _classify(sqlite3.OperationalError("readonly"), self.path)
            try:
                self._db.execute("BEGIN IMMEDIATE")
                self._db.execute(
                    f"INSERT INTO plans ({_COLUMNS}, plan_json) VALUES "
                    "(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                    row,
                )
                self._db.execute("COMMIT")
            except sqlite3.Error as exc:
                self._rollback()
                error = _classify(exc, self.path)
                self._health = _health_of(error)
                raise error from None
            self._health = "ok"

    def get(self, plan_id: str) -> PlanRecord | None:
        with self._lock:
            try:
                row = self._db.execute(
                    f"SELECT {_COLUMNS}, plan_json FROM plans WHERE id = ?", (plan_id,)
                ).fetchone()
            except sqlite3.Error as exc:
                raise _classify(exc, self.path) from None
        return _record(row) if row else None

    def list(
        self,
        *,
        limit: int,
        before: tuple[datetime, str] | None = None,
        since: datetime | None = None,
        until: datetime | None = None,
        status: str | None = None,
    ) -> list[PlanRecord]:
        where, args = [], []
        if before is not None:
            where.append("(created_us < ? OR (created_us = ? AND id < ?))")
            us = _to_us(before[0])
            args += [us, us, before[1]]
        if since is not None:
            where.append("created_us >= ?")
            args.append(_to_us(since))
        if until is not None:
            where.append("created_us < ?")
            args.append(_to_us(until))
        if status is not None:
            where.append("status = ?")
            args.append(status)
        sql = f"SELECT {_COLUMNS}, '' FROM plans"
        if where:
            sql += " WHERE " + " AND ".join(where)
        sql += " ORDER BY created_us DESC, id DESC LIMIT ?"
        args.append(limit)
        with self._lock:
            try:
                rows = self._db.execute(sql, args).fetchall()
            except sqlite3.Error as exc:
                raise _classify(exc, self.path) from None
        return [_record(row) for row in rows]

    def delete(self, plan_id: str) -> bool:
        with self._lock:
            if self._health == "read_only":
                raise _classify(sqlite3.OperationalError("readonly"), self.path)
            try:
                cursor = self._db.execute("DELETE FROM plans WHERE id = ?", (plan_id,))
            except sqlite3.Error as exc:
                raise _classify(exc, self.path) from None
            # Deleting frees pages, so a full store may take plans again.
            if cursor.rowcount and self._health == "full":
                self._health = "ok"
            return cursor.rowcount > 0

    def count(self) -> int:
        with self._lock:
            try:
                return self._db.execute("SELECT count(*) FROM plans").fetchone()[0]
            except sqlite3.Error as exc:
                raise _classify(exc, self.path) from None

    def health(self) -> StoreHealth:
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

    def _rollback(self) -> None:
        try:
            self._db.execute("ROLLBACK")
        except sqlite3.Error:
            pass  # No transaction open: SQLite already rolled it back.


def _health_of(error: StoreError) -> StoreHealth:
    if isinstance(error, StoreReadOnly):
        return "read_only"
    if isinstance(error, StoreFull):
        return "full"
    return "unavailable"


def _record(row: tuple) -> PlanRecord:
    return PlanRecord(
        id=row[0],
        created_at=_from_us(row[1]),
        status=row[2],
        reason=row[3],
        heading_deg=row[4],
        miss_distance_m=row[5],
        release_model=row[6],
        wall_ms=row[7],
        queue_ms=row[8],
        solve_ms=row[9],
        total_ms=row[10],
        replanned_from=row[11],
        plan_json=row[12],
    )
