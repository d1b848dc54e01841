"""The rows both stores keep: their columns, record <-> row, and the numbered insert.

A plan or a job is the same row in SQLite and in PostgreSQL but for two
things, which a :class:`Dialect` says: the driver's placeholder, and how a
time is kept (SQLite: microseconds since the epoch in an integer column,
``created_us``; PostgreSQL: a ``timestamptz``, ``created_at``). What differs
in kind stays with each store: the schema and its migrations, the claims and
leases of jobs, and how a driver's error becomes a ``StoreError``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

from server.store.base import JobRecord, PlanRecord

LISTED_FIELDS = (
    "id",
    "created_at",
    "status",
    "reason",
    "heading_deg",
    "miss_distance_m",
    "release_model",
    "wall_ms",
    "queue_ms",
    "solve_ms",
    "total_ms",
    "replanned_from",
)
"""The fields of a plan a listing reads, in row order (a listing leaves the plan JSON out)."""

PLAN_FIELDS = (*LISTED_FIELDS, "plan_json", "seq", "request_key", "reused_from")
"""A whole plan row, in the order ``plan_record`` reads it."""

NEW_JOB_FIELDS = ("id", "kind", "payload_json", "deadline_s", "created_at", "replanned_from")
"""The fields of a job as it is accepted, in row order; each store adds its claim."""

JOB_FIELDS = (*NEW_JOB_FIELDS, "state", "claimed_by", "problem_json")
"""A job row, in the order ``job_record`` reads it."""

NEXT_SEQ = "UPDATE store_sequence SET last_seq = last_seq + 1 RETURNING last_seq"
"""The next plan number. The counter row stays locked until the transaction commits (the
write lock of SQLite's BEGIN IMMEDIATE, PostgreSQL's row lock), so plans are numbered in
the order they become visible: a poller syncing by ``seq`` never skips one."""


@dataclass(frozen=True)
class Dialect:
    """What a store's SQL says differently about the same rows."""

    mark: str
    """The driver's placeholder: ``?`` for sqlite3, ``%s`` for psycopg."""
    created: str
    """The column that keeps ``created_at``."""
    to_db: Callable[[datetime], Any]
    """A time as its column keeps it; naive times are UTC."""
    from_db: Callable[[Any], datetime]
    """A time read back from its column, aware and in UTC."""

    def columns(self, fields: tuple[str, ...]) -> str:
        """The column list of these record fields."""
        return ", ".join(self.created if name == "created_at" else name for name in fields)

    def marks(self, count: int) -> str:
        return ", ".join([self.mark] * count)


def plan_columns(dialect: Dialect, seq: str = "seq", keyed: bool = True) -> str:
    """A whole plan row's columns. ``seq``: the column that numbers plans; ``keyed=False``
    reads NULL for ``request_key`` and ``reused_from`` (a store from before they existed)."""
    keys = "request_key, reused_from" if keyed else "NULL, NULL"
    return f"{dialect.columns(LISTED_FIELDS)}, plan_json, {seq}, {keys}"


def plan_insert(dialect: Dialect, record: PlanRecord, seq: int) -> tuple[str, tuple[Any, ...]]:
    """The INSERT of one plan numbered ``seq`` (from :data:`NEXT_SEQ`), and its values."""
    values = {name: getattr(record, name) for name in PLAN_FIELDS}
    values["created_at"] = dialect.to_db(record.created_at)
    values["seq"] = seq
    sql = (
        f"INSERT INTO plans ({dialect.columns(PLAN_FIELDS)}) "
        f"VALUES ({dialect.marks(len(PLAN_FIELDS))})"
    )
    return sql, tuple(values.values())


def insert_plan(
    execute: Callable[[str, tuple[Any, ...]], Any], dialect: Dialect, record: PlanRecord
) -> None:
    """Number and insert one plan with a connection's ``execute``, inside its transaction."""
    (seq,) = execute(NEXT_SEQ, ()).fetchone()
    execute(*plan_insert(dialect, record, seq))


def plan_record(dialect: Dialect, row: tuple[Any, ...]) -> PlanRecord:
    """A plan read back: a whole row (``plan_columns``), or a listing's, which ends at ``seq``."""
    named = dict(zip(PLAN_FIELDS, row, strict=False))
    named["created_at"] = dialect.from_db(named["created_at"])
    return PlanRecord(**named)


def new_job_values(dialect: Dialect, job: JobRecord) -> tuple[Any, ...]:
    """The values of :data:`NEW_JOB_FIELDS` for a job being accepted."""
    values = {name: getattr(job, name) for name in NEW_JOB_FIELDS}
    values["created_at"] = dialect.to_db(job.created_at)
    return tuple(values.values())


def job_record(dialect: Dialect, row: tuple[Any, ...]) -> JobRecord:
    """A job read back from the columns ``dialect.columns(JOB_FIELDS)``."""
    named = dict(zip(JOB_FIELDS, row, strict=True))
    named["created_at"] = dialect.from_db(named["created_at"])
    return JobRecord(**named)


def to_us(moment: datetime) -> int:
    """Microseconds since the epoch, as SQLite keeps a time; naive times are UTC."""
    if moment.tzinfo is None:
        moment = moment.replace(tzinfo=UTC)
    return int(round(moment.timestamp() * 1e6))


def from_us(us: int) -> datetime:
    return datetime.fromtimestamp(us / 1e6, tz=UTC)


def aware(moment: datetime) -> datetime:
    """Naive times are UTC, in PostgreSQL as in SQLite."""
    return moment if moment.tzinfo is not None else moment.replace(tzinfo=UTC)


def in_utc(moment: datetime) -> datetime:
    return moment.astimezone(UTC)


SQLITE = Dialect(mark="?", created="created_us", to_db=to_us, from_db=from_us)
POSTGRES = Dialect(mark="%s", created="created_at", to_db=aware, from_db=in_utc)
