"""The job queue of the SQLite store: accepted jobs survive a restart of the one service.

One SQLite file serves one service process (docs/deployment.md), so a claim
held by any other replica id is a claim of a process that is gone: the new
process takes such jobs at once instead of waiting for their leases. Times
are the machine's clock in microseconds, as the plans' are.
"""

from __future__ import annotations

import sqlite3
import time
from collections.abc import Callable
from typing import TypeVar

from server.store.base import JobRecord, PlanRecord
from server.store.rows import (
    JOB_FIELDS,
    NEW_JOB_FIELDS,
    SQLITE,
    insert_plan,
    job_record,
    new_job_values,
)

T = TypeVar("T")

JOBS_SCHEMA = """
CREATE TABLE jobs (
    id             TEXT PRIMARY KEY,
    kind           TEXT NOT NULL,
    payload_json   TEXT NOT NULL,
    deadline_s     REAL NOT NULL,
    created_us     INTEGER NOT NULL,
    replanned_from TEXT,
    state          TEXT NOT NULL DEFAULT 'queued',
    claimed_by     TEXT,
    lease_until_us INTEGER,
    problem_json   TEXT,
    expires_us     INTEGER
);
"""
"""Version 3 of the SQLite schema: the jobs, until their plan is stored."""

_JOB_COLUMNS = SQLITE.columns(JOB_FIELDS)


def _now_us(after_s: float = 0.0) -> int:
    return int((time.time() + after_s) * 1e6)


class SqliteJobQueue:
    """The ``PlanStore`` job methods on SQLite; mixed into ``SqlitePlanStore``."""

    # SqlitePlanStore provides these: the methods each under its lock, SQLite's errors
    # classified; the connection is used bare only inside a ``_transaction`` body.
    _db: sqlite3.Connection
    _version: int
    _writable: bool

    def _read(self, sql: str, args: tuple) -> list[tuple]:
        raise NotImplementedError

    def _write(self, sql: str, args: tuple, for_plan: bool = False) -> tuple[int, list[tuple]]:
        """One statement in its own transaction: (rows changed, rows returned); ``for_plan``:
        it accepts a job, so a full disk refuses it without room for the plan to come."""
        raise NotImplementedError

    def _transaction(self, body: Callable[[], T], size: int = 0) -> T:
        """``body`` inside BEGIN IMMEDIATE ... COMMIT, rolled back if it raises; ``size``
        is about the bytes it writes (a plan's JSON), for a full disk's reserve."""
        raise NotImplementedError

    def _delete_row(self, table: str, row_id: str) -> bool:
        """Delete by id, with the reserve's room on a full disk."""
        raise NotImplementedError

    def add_job(self, job: JobRecord, replica: str, lease_s: float) -> None:
        self._write(
            f"INSERT INTO jobs ({SQLITE.columns(NEW_JOB_FIELDS)}, state, claimed_by, "
            f"lease_until_us) VALUES ({SQLITE.marks(len(NEW_JOB_FIELDS))}, 'queued', ?, ?)",
            (*new_job_values(SQLITE, job), replica, _now_us(lease_s)),
            for_plan=True,
        )

    def get_job(self, job_id: str) -> JobRecord | None:
        if self._version < 3:
            return None  # A read-only store from before jobs were stored has none.
        rows = self._read(
            f"SELECT {_JOB_COLUMNS} FROM jobs WHERE id = ? "
            "AND (state <> 'failed' OR expires_us > ?)",
            (job_id, _now_us()),
        )
        return job_record(SQLITE, rows[0]) if rows else None

    def claim_jobs(self, replica: str, lease_s: float, limit: int) -> list[JobRecord]:
        if limit <= 0 or self._version < 3 or not self._writable:
            return []
        now = _now_us()
        self._write("DELETE FROM jobs WHERE state = 'failed' AND expires_us < ?", (now,))
        _, rows = self._write(
            "UPDATE jobs SET claimed_by = ?, lease_until_us = ?, state = 'queued' "
            "WHERE id IN (SELECT id FROM jobs WHERE state <> 'failed' "
            "AND (claimed_by IS NULL OR claimed_by <> ? OR lease_until_us < ?) "
            f"ORDER BY created_us LIMIT ?) RETURNING {_JOB_COLUMNS}",
            (replica, _now_us(lease_s), replica, now, limit),
        )
        return sorted((job_record(SQLITE, row) for row in rows), key=lambda j: j.created_at)

    def renew_leases(self, replica: str, states: dict[str, str], lease_s: float) -> set[str]:
        held: set[str] = set()
        until = _now_us(lease_s)
        for job_id, state in states.items():
            changed, _ = self._write(
                "UPDATE jobs SET lease_until_us = ?, state = ? "
                "WHERE id = ? AND claimed_by = ? AND state <> 'failed'",
                (until, state, job_id, replica),
            )
            if changed:
                held.add(job_id)
        return held

    def release_job(self, job_id: str, replica: str) -> None:
        self._write(
            "UPDATE jobs SET claimed_by = NULL, lease_until_us = NULL, state = 'queued' "
            "WHERE id = ? AND claimed_by = ? AND state <> 'failed'",
            (job_id, replica),
        )

    def finish_job(self, job_id: str, replica: str, record: PlanRecord) -> bool:
        def body() -> bool:
            held = self._db.execute(
                "DELETE FROM jobs WHERE id = ? AND claimed_by = ? AND state <> 'failed'",
                (job_id, replica),
            ).rowcount
            if held:
                insert_plan(self._db.execute, SQLITE, record)
            return held > 0

        return self._transaction(body, len(record.plan_json))

    def fail_job(self, job_id: str, replica: str, problem_json: str, keep_s: float) -> bool:
        changed, _ = self._write(
            "UPDATE jobs SET state = 'failed', problem_json = ?, claimed_by = NULL, "
            "lease_until_us = NULL, expires_us = ? "
            "WHERE id = ? AND claimed_by = ? AND state <> 'failed'",
            (problem_json, _now_us(keep_s), job_id, replica),
        )
        return changed > 0

    def delete_job(self, job_id: str) -> bool:
        return self._delete_row("jobs", job_id)
