"""Stored sorties in both stores: the record, the ``SortieStore`` protocol, the rows.

A sortie is one row of ``sorties``: its request, its layout (the routes found, the
plan id of every drop), its state ("running" until its answer is assembled, then
"done" with ``sortie_json``, or "failed" with ``problem_json``) and the claim of the
replica that tends it: ``claimed_by`` until ``lease_until_s`` (Unix seconds). Its drops
are plain plan jobs of the job queue (``server.jobs``), stored as plans under the ids
the layout gave them, so a sortie whose replica died is taken up by another, which
finds its drops planned or queued and assembles the answer.
"""

from __future__ import annotations

import builtins
import time
from dataclasses import dataclass
from datetime import datetime
from typing import Any, ClassVar, Protocol

from server.store.rows import Dialect

SORTIE_FIELDS = (
    "id",
    "created_at",
    "state",
    "request_json",
    "layout_json",
    "sortie_json",
    "problem_json",
)

SQLITE_SORTIES = """
CREATE TABLE sorties (
    id            TEXT PRIMARY KEY,
    created_us    INTEGER NOT NULL,
    state         TEXT NOT NULL,
    request_json  TEXT NOT NULL,
    layout_json   TEXT NOT NULL,
    sortie_json   TEXT,
    problem_json  TEXT,
    claimed_by    TEXT,
    lease_until_s REAL
);
CREATE INDEX sorties_running ON sorties (lease_until_s) WHERE state = 'running';
"""

POSTGRES_SORTIES = """
CREATE TABLE sorties (
    id            text PRIMARY KEY,
    created_at    timestamptz NOT NULL,
    state         text NOT NULL,
    request_json  text NOT NULL,
    layout_json   text NOT NULL,
    sortie_json   text,
    problem_json  text,
    claimed_by    text,
    lease_until_s double precision
);
CREATE INDEX sorties_running ON sorties (lease_until_s) WHERE state = 'running';
"""


@dataclass(frozen=True)
class SortieRecord:
    id: str
    created_at: datetime
    state: str
    request_json: str
    layout_json: str
    sortie_json: str | None = None
    problem_json: str | None = None


class SortieStore(Protocol):
    """What the service needs of a store to keep sorties (both stores implement it)."""

    def add_sortie(self, record: SortieRecord, replica: str, lease_s: float) -> None: ...

    def get_sortie(self, sortie_id: str) -> SortieRecord | None: ...

    def finish_sortie(
        self, sortie_id: str, replica: str, state: str, sortie_json: str | None, problem: str | None
    ) -> bool:
        """Store the answer (or the problem) if ``replica`` still holds the sortie."""
        ...

    def renew_sorties(self, replica: str, ids: builtins.list[str], lease_s: float) -> None: ...

    def claim_sorties(
        self, replica: str, lease_s: float, limit: int
    ) -> builtins.list[SortieRecord]:
        """Running sorties whose lease ran out, now held by ``replica``."""
        ...

    def count_stored(self, plan_ids: builtins.list[str]) -> int:
        """How many of these plans are stored."""
        ...


class SortieRows:
    """The sorties' SQL, written once on the dialects; mixed into both stores, which give
    ``_read`` and ``_sortie_write`` (one statement, committed: rows changed)."""

    _dialect: ClassVar[Dialect]
    _one_replica: ClassVar[bool] = False
    """True for a store that one service process holds (SQLite's data directory lock): a
    sortie claimed by another replica id is then a dead process's, taken up at once rather
    than after its lease, as the SQLite job queue takes such jobs."""

    def _read(self, sql: str, args: tuple[Any, ...]) -> builtins.list[tuple[Any, ...]]:
        raise NotImplementedError

    def _sortie_write(self, sql: str, args: tuple[Any, ...]) -> int:
        raise NotImplementedError

    def add_sortie(self, record: SortieRecord, replica: str, lease_s: float) -> None:
        d = self._dialect
        sql = (
            f"INSERT INTO sorties ({d.columns(SORTIE_FIELDS)}, claimed_by, lease_until_s) "
            f"VALUES ({d.marks(len(SORTIE_FIELDS) + 2)})"
        )
        values = (
            record.id,
            d.to_db(record.created_at),
            record.state,
            record.request_json,
            record.layout_json,
            record.sortie_json,
            record.problem_json,
            replica,
            time.time() + lease_s,
        )
        self._sortie_write(sql, values)

    def get_sortie(self, sortie_id: str) -> SortieRecord | None:
        d = self._dialect
        rows = self._read(
            f"SELECT {d.columns(SORTIE_FIELDS)} FROM sorties WHERE id = {d.mark}", (sortie_id,)
        )
        return self._record(rows[0]) if rows else None

    def _record(self, row: tuple[Any, ...]) -> SortieRecord:
        named = dict(zip(SORTIE_FIELDS, row, strict=True))
        named["created_at"] = self._dialect.from_db(named["created_at"])
        return SortieRecord(**named)

    def finish_sortie(
        self, sortie_id: str, replica: str, state: str, sortie_json: str | None, problem: str | None
    ) -> bool:
        m = self._dialect.mark
        sql = (
            f"UPDATE sorties SET state = {m}, sortie_json = {m}, problem_json = {m}, "
            f"claimed_by = NULL, lease_until_s = NULL WHERE id = {m} AND claimed_by = {m} "
            "AND state = 'running'"
        )
        return self._sortie_write(sql, (state, sortie_json, problem, sortie_id, replica)) > 0

    def renew_sorties(self, replica: str, ids: builtins.list[str], lease_s: float) -> None:
        m = self._dialect.mark
        for sortie_id in ids:
            self._sortie_write(
                f"UPDATE sorties SET lease_until_s = {m} WHERE id = {m} AND claimed_by = {m}",
                (time.time() + lease_s, sortie_id, replica),
            )

    def claim_sorties(
        self, replica: str, lease_s: float, limit: int
    ) -> builtins.list[SortieRecord]:
        d, m = self._dialect, self._dialect.mark
        now = time.time()
        # A lease run out; in a one-replica store also a claim that is not this replica's.
        free = f"(lease_until_s < {m} OR ({m} AND claimed_by <> {m}))"
        rows = self._read(
            f"SELECT {d.columns(SORTIE_FIELDS)} FROM sorties WHERE state = 'running' AND "
            f"{free} ORDER BY lease_until_s LIMIT {m}",
            (now, self._one_replica, replica, limit),
        )
        claimed = []
        for row in rows:
            record = self._record(row)
            # Only one replica's update finds the sortie still free.
            taken = self._sortie_write(
                f"UPDATE sorties SET claimed_by = {m}, lease_until_s = {m} WHERE id = {m} "
                f"AND state = 'running' AND {free}",
                (replica, time.time() + lease_s, record.id, now, self._one_replica, replica),
            )
            if taken:
                claimed.append(record)
        return claimed

    def count_stored(self, plan_ids: builtins.list[str]) -> int:
        if not plan_ids:
            return 0
        marks = self._dialect.marks(len(plan_ids))
        rows = self._read(f"SELECT count(*) FROM plans WHERE id IN ({marks})", tuple(plan_ids))
        return int(rows[0][0])
