"""A plan's flights: the record, the ``FlightStore`` protocol, the tables and their SQL.

A flight is one row of ``flights``: its id, the plan it flew (``plan_id``), when it was
stored, the columns a listing shows (outcome, stack, predicted miss, the flown track's
length) and the report as posted (``schemas.FlightReport`` as JSON, last in the row: a
listing leaves it). A flight is stored only while its plan is (one statement: the insert
finds the plan or stores nothing), and a plan's delete deletes its flights in the same
transaction (PostgreSQL's foreign key cascades too, and refuses a flight whose plan is
gone, so a delete racing a post leaves no flight behind). The SQL is written once on
:mod:`server.store.rows`' dialects; each store gives ``_read`` and ``_flight_write`` (one
statement, committed: rows changed).
"""

from __future__ import annotations

import builtins
from dataclasses import dataclass
from datetime import datetime
from typing import Any, ClassVar, Protocol

from server.store.rows import Dialect, older_than

LISTED_FLIGHT_FIELDS = (
    "id",
    "plan_id",
    "created_at",
    "outcome",
    "stack",
    "predicted_miss_m",
    "flown_samples",
)
"""A flight's row without its report, in the order ``_record`` reads it."""

FLIGHT_FIELDS = (*LISTED_FLIGHT_FIELDS, "report_json")

SQLITE_FLIGHTS = """
CREATE TABLE flights (
    id               TEXT PRIMARY KEY,
    plan_id          TEXT NOT NULL,
    created_us       INTEGER NOT NULL,
    outcome          TEXT NOT NULL,
    stack            TEXT NOT NULL,
    predicted_miss_m REAL,
    flown_samples    INTEGER NOT NULL,
    report_json      TEXT NOT NULL
);
CREATE INDEX flights_of_plan ON flights (plan_id, created_us DESC, id DESC);
"""

POSTGRES_FLIGHTS = """
CREATE TABLE flights (
    id               text PRIMARY KEY,
    plan_id          text NOT NULL REFERENCES plans (id) ON DELETE CASCADE,
    created_at       timestamptz NOT NULL,
    outcome          text NOT NULL,
    stack            text NOT NULL,
    predicted_miss_m double precision,
    flown_samples    integer NOT NULL,
    report_json      text NOT NULL
);
CREATE INDEX flights_of_plan ON flights (plan_id, created_at DESC, id DESC);
"""


@dataclass(frozen=True)
class FlightRecord:
    """One stored flight: the listing's columns, and the report when it was read with it."""

    id: str
    plan_id: str
    created_at: datetime
    outcome: str
    stack: str
    predicted_miss_m: float | None
    flown_samples: int
    report_json: str | None = None
    """``schemas.FlightReport`` as JSON; None in what a listing reads."""

    def summary(self) -> dict[str, Any]:
        """The fields of ``schemas.FlightSummary``."""
        return {name: getattr(self, name) for name in LISTED_FLIGHT_FIELDS}


class FlightStore(Protocol):
    """What the service needs of a store to keep flights (both stores implement it)."""

    def put_flight(self, record: FlightRecord) -> bool:
        """Store a flight of a stored plan, committed before it returns; False (nothing
        stored) when there is no plan ``record.plan_id``."""
        ...

    def get_flight(self, plan_id: str, flight_id: str) -> FlightRecord | None:
        """The flight with its report, or None."""
        ...

    def list_flights(
        self, plan_id: str, *, limit: int, before: tuple[datetime, str] | None = None
    ) -> builtins.list[FlightRecord]:
        """The plan's flights without their reports, newest first; ``before`` is the
        (created_at, id) of the last item of the page before."""
        ...


def flight_deletes(dialect: Dialect) -> builtins.list[str]:
    """The statements that delete a plan (its id the one argument of each) and its flights,
    in the order one transaction runs them; the last one's row count is the plan's."""
    return [
        f"DELETE FROM flights WHERE plan_id = {dialect.mark}",
        f"DELETE FROM plans WHERE id = {dialect.mark}",
    ]


class FlightRows:
    """The flights' SQL; mixed into both stores."""

    _dialect: ClassVar[Dialect]
    _guarded_insert: ClassVar[bool] = True
    """Whether the insert itself looks for the plan (SQLite); PostgreSQL's foreign key does,
    and ``_flight_write`` answers 0 rows for its violation (a typed INSERT ... SELECT of
    parameters would need casts there)."""

    def _read(self, sql: str, args: tuple[Any, ...]) -> builtins.list[tuple[Any, ...]]:
        raise NotImplementedError

    def _flight_write(self, sql: str, args: tuple[Any, ...], size: int) -> int:
        raise NotImplementedError

    def _has_flights(self) -> bool:
        """Whether the store has its ``flights`` table (a read-only store from before may not)."""
        return True

    def put_flight(self, record: FlightRecord) -> bool:
        if record.report_json is None:
            raise ValueError("a flight is stored with its report")
        d = self._dialect
        columns, marks = d.columns(FLIGHT_FIELDS), d.marks(len(FLIGHT_FIELDS))
        values = {name: getattr(record, name) for name in FLIGHT_FIELDS}
        values["created_at"] = d.to_db(record.created_at)
        args: tuple[Any, ...] = tuple(values.values())
        if self._guarded_insert:
            # One statement: the plan is there and the flight stored, or nothing is.
            sql = (
                f"INSERT INTO flights ({columns}) SELECT {marks} "
                f"WHERE EXISTS (SELECT 1 FROM plans WHERE id = {d.mark})"
            )
            args = (*args, record.plan_id)
        else:
            sql = f"INSERT INTO flights ({columns}) VALUES ({marks})"
        return self._flight_write(sql, args, len(record.report_json)) > 0

    def get_flight(self, plan_id: str, flight_id: str) -> FlightRecord | None:
        if not self._has_flights():
            return None
        d = self._dialect
        sql = (
            f"SELECT {d.columns(FLIGHT_FIELDS)} FROM flights "
            f"WHERE id = {d.mark} AND plan_id = {d.mark}"
        )
        rows = self._read(sql, (flight_id, plan_id))
        return self._flight(rows[0]) if rows else None

    def list_flights(
        self, plan_id: str, *, limit: int, before: tuple[datetime, str] | None = None
    ) -> builtins.list[FlightRecord]:
        if not self._has_flights():
            return []
        d = self._dialect
        sql = f"SELECT {d.columns(LISTED_FLIGHT_FIELDS)} FROM flights WHERE plan_id = {d.mark}"
        args: list[Any] = [plan_id]
        if before is not None:
            clause, after = older_than(d, before)
            sql += f" AND {clause}"
            args += after
        sql += f" ORDER BY {d.created} DESC, id DESC LIMIT {d.mark}"
        return [self._flight(row) for row in self._read(sql, (*args, limit))]

    def _flight(self, row: tuple[Any, ...]) -> FlightRecord:
        named = dict(zip(FLIGHT_FIELDS, row, strict=False))
        named["created_at"] = self._dialect.from_db(named["created_at"])
        return FlightRecord(**named)
