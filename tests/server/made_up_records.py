"""Made-up plan and job records for the tests of the stores and of the job board, and an
empty SQLite store as an older firedrop left it, for the migrations' tests.

What a record holds does not matter there, only that it is stored and read back whole:
a plan's JSON is padding, a job's payload the smallest request.
"""

from __future__ import annotations

import json
import sqlite3
from datetime import UTC, datetime
from pathlib import Path

from server.store import PlanRecord
from server.store.base import JobRecord
from server.store.sqlite import store as sqlite_store

T0 = datetime(2026, 1, 1, tzinfo=UTC)


def plan(plan_id: str, created: datetime, status: str = "optimal") -> PlanRecord:
    return PlanRecord(
        id=plan_id,
        created_at=created,
        status=status,
        reason=None,
        heading_deg=12.0,
        miss_distance_m=0.1,
        release_model="immediate",
        wall_ms=100.0,
        queue_ms=1.0,
        solve_ms=99.0,
        total_ms=101.0,
        replanned_from=None,
        plan_json=json.dumps({"id": plan_id, "padding": "x" * 2000}),
    )


def job(job_id: str, created: datetime = T0) -> JobRecord:
    return JobRecord(
        id=job_id,
        kind="plan",
        payload_json=json.dumps({"request": {"payload": {"mass_kg": 0.85}}}),
        deadline_s=5.0,
        created_at=created,
    )


def sqlite_at_version(path: Path, version: int) -> sqlite3.Connection:
    """An open SQLite store of schema ``version`` (its migrations 1 to ``version``), empty."""
    db = sqlite3.connect(path, isolation_level=None)
    steps = "".join(sqlite_store._MIGRATIONS[v] for v in range(1, version + 1))
    db.executescript(f"BEGIN; {steps} PRAGMA user_version = {version}; COMMIT;")
    return db
