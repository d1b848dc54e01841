"""The job queue of the PostgreSQL store: claims with leases, shared by every replica.

Replicas claim with ``FOR UPDATE SKIP LOCKED``, so two never take the same
job; each claim holds a lease (``lease_until``, the database's clock, so the
replicas' clocks do not matter) that its replica renews while it works. A job
whose replica died is claimable again once its lease ends. Completion deletes
the job and stores its plan in one transaction, and only if the replica still
holds the claim: a job taken over is stored once, by whoever holds it.
"""

from __future__ import annotations

from contextlib import AbstractContextManager
from typing import Any

import psycopg

from server.store.base import JobRecord, PlanRecord
from server.store.rows import (
    JOB_FIELDS,
    NEW_JOB_FIELDS,
    POSTGRES,
    insert_plan,
    job_record,
    new_job_values,
)

_LEASE = "now() + make_interval(secs => %s)"
_JOB_COLUMNS = POSTGRES.columns(JOB_FIELDS)


class PostgresJobQueue:
    """The ``PlanStore`` job methods on PostgreSQL; mixed into ``PostgresPlanStore``."""

    def _connection(self, write: bool = False) -> AbstractContextManager[psycopg.Connection[Any]]:
        raise NotImplementedError  # PostgresPlanStore's pooled connections.

    def add_job(self, job: JobRecord, replica: str, lease_s: float) -> None:
        with self._connection(write=True) as db:
            db.execute(
                f"INSERT INTO jobs ({POSTGRES.columns(NEW_JOB_FIELDS)}, state, claimed_by, "
                f"lease_until) VALUES ({POSTGRES.marks(len(NEW_JOB_FIELDS))}, 'queued', %s, "
                f"{_LEASE})",
                (*new_job_values(POSTGRES, job), replica, lease_s),
            )

    def get_job(self, job_id: str) -> JobRecord | None:
        with self._connection() as db:
            row = db.execute(
                f"SELECT {_JOB_COLUMNS} FROM jobs WHERE id = %s "
                "AND (state <> 'failed' OR expires_at > now())",
                (job_id,),
            ).fetchone()
        return job_record(POSTGRES, row) if row else None

    def claim_jobs(self, replica: str, lease_s: float, limit: int) -> list[JobRecord]:
        if limit <= 0:
            return []
        with self._connection(write=True) as db, db.transaction():
            # Failed jobs past their retention go here, where some replica passes often.
            db.execute("DELETE FROM jobs WHERE state = 'failed' AND expires_at < now()")
            rows = db.execute(
                f"UPDATE jobs SET claimed_by = %s, lease_until = {_LEASE}, state = 'queued' "
                "WHERE id IN (SELECT id FROM jobs WHERE state <> 'failed' "
                "AND (claimed_by IS NULL OR lease_until < now()) "
                "ORDER BY created_at LIMIT %s FOR UPDATE SKIP LOCKED) "
                f"RETURNING {_JOB_COLUMNS}",
                (replica, lease_s, limit),
            ).fetchall()
        return sorted((job_record(POSTGRES, row) for row in rows), key=lambda j: j.created_at)

    def renew_leases(self, replica: str, states: dict[str, str], lease_s: float) -> set[str]:
        if not states:
            return set()
        with self._connection(write=True) as db:
            rows = db.execute(
                f"UPDATE jobs SET lease_until = {_LEASE}, state = v.state "
                "FROM (SELECT unnest(%s::text[]) AS id, unnest(%s::text[]) AS state) AS v "
                "WHERE jobs.id = v.id AND jobs.claimed_by = %s AND jobs.state <> 'failed' "
                "RETURNING jobs.id",
                (lease_s, list(states), list(states.values()), replica),
            ).fetchall()
        return {row[0] for row in rows}

    def release_job(self, job_id: str, replica: str) -> None:
        with self._connection(write=True) as db:
            db.execute(
                "UPDATE jobs SET claimed_by = NULL, lease_until = NULL, state = 'queued' "
                "WHERE id = %s AND claimed_by = %s AND state <> 'failed'",
                (job_id, replica),
            )

    def finish_job(self, job_id: str, replica: str, record: PlanRecord) -> bool:
        with self._connection(write=True) as db, db.transaction():
            held = db.execute(
                "DELETE FROM jobs WHERE id = %s AND claimed_by = %s AND state <> 'failed' "
                "RETURNING id",
                (job_id, replica),
            ).fetchone()
            if held is None:
                return False
            insert_plan(db.execute, POSTGRES, record)
        return True

    def fail_job(self, job_id: str, replica: str, problem_json: str, keep_s: float) -> bool:
        with self._connection(write=True) as db:
            held = db.execute(
                "UPDATE jobs SET state = 'failed', problem_json = %s, claimed_by = NULL, "
                "lease_until = NULL, expires_at = now() + make_interval(secs => %s) "
                "WHERE id = %s AND claimed_by = %s AND state <> 'failed' RETURNING id",
                (problem_json, keep_s, job_id, replica),
            ).fetchone()
        return held is not None

    def delete_job(self, job_id: str) -> bool:
        with self._connection(write=True) as db:
            cursor = db.execute("DELETE FROM jobs WHERE id = %s", (job_id,))
        return cursor.rowcount > 0
