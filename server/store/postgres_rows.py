"""Rows of the PostgreSQL store: a plan inserted with its ``seq``, plans and jobs read back."""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Any

import psycopg

from server.store.base import JobRecord, PlanRecord

PLAN_COLUMNS = (
    "id, created_at, status, reason, heading_deg, miss_distance_m, release_model, "
    "wall_ms, queue_ms, solve_ms, total_ms, replanned_from"
)
FULL_PLAN_COLUMNS = f"{PLAN_COLUMNS}, plan_json, seq, request_key, reused_from"
"""A whole plan row, as ``plan_record`` reads it."""
JOB_COLUMNS = (
    "id, kind, payload_json, deadline_s, created_at, replanned_from, state, claimed_by, "
    "problem_json"
)


def insert_plan(db: psycopg.Connection[Any], record: PlanRecord) -> None:
    """Number and insert one plan, inside the caller's transaction.

    The counter row stays locked until the transaction commits, so plans are
    numbered in the order they become visible (what ``stored_after`` relies on).
    """
    row = db.execute("UPDATE store_sequence SET last_seq = last_seq + 1 RETURNING last_seq")
    seq = row.fetchone()
    assert seq is not None, "store_sequence has its one row from migration 1"
    db.execute(
        f"INSERT INTO plans ({PLAN_COLUMNS}, plan_json, seq, request_key, reused_from) VALUES "
        "(%s, %s, %s, %s, %s, %s, %s, %s, %s, %s, %s, %s, %s, %s, %s, %s)",
        (
            record.id,
            aware(record.created_at),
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
            seq[0],
            record.request_key,
            record.reused_from,
        ),
    )


def aware(moment: datetime) -> datetime:
    """Naive times are UTC, as in the SQLite store."""
    return moment if moment.tzinfo is not None else moment.replace(tzinfo=UTC)


def plan_record(row: tuple[Any, ...]) -> PlanRecord:
    return PlanRecord(
        id=row[0],
        created_at=row[1].astimezone(UTC),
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
        seq=row[13],
        request_key=row[14] if len(row) > 14 else None,
        reused_from=row[15] if len(row) > 15 else None,
    )


def job_record(row: tuple[Any, ...]) -> JobRecord:
    return JobRecord(
        id=row[0],
        kind=row[1],
        payload_json=row[2],
        deadline_s=row[3],
        created_at=row[4].astimezone(UTC),
        replanned_from=row[5],
        state=row[6],
        claimed_by=row[7],
        problem_json=row[8],
    )
