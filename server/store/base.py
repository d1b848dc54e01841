"""The plan store's interface: records, errors and the ``PlanStore`` protocol."""

from __future__ import annotations

import builtins
from dataclasses import dataclass
from datetime import datetime
from typing import Any, Literal, Protocol

StoreHealth = Literal["ok", "read_only", "full", "unavailable"]


@dataclass(frozen=True)
class PlanRecord:
    """One stored plan: the plan JSON (request included) and the columns listings need."""

    id: str
    created_at: datetime
    status: str
    reason: str | None
    heading_deg: float | None
    miss_distance_m: float | None
    release_model: str
    wall_ms: float
    queue_ms: float
    solve_ms: float
    total_ms: float
    replanned_from: str | None
    plan_json: str
    seq: int | None = None
    """The store's sequence number: plans are numbered as they are stored, never reused."""
    request_key: str | None = None
    """``server.request_key`` of a plan that may answer an identical request again, else None."""
    reused_from: str | None = None
    """For a plan answered from the store: the id of the plan whose solve it carries."""

    def summary(self) -> dict[str, Any]:
        """The fields of ``schemas.PlanSummary``."""
        return {
            "id": self.id,
            "created_at": self.created_at,
            "status": self.status,
            "reason": self.reason,
            "heading_deg": self.heading_deg,
            "miss_distance_m": self.miss_distance_m,
            "release_model": self.release_model,
            "wall_ms": self.wall_ms,
            "seq": self.seq,
        }


@dataclass(frozen=True)
class JobRecord:
    """One accepted plan job as the store keeps it until its plan is stored.

    ``state`` is "queued" (waiting, or claimed and in a replica's solver pool),
    "running" (a worker solves it) or "failed" (``problem_json`` says why, kept
    for ``FIREDROP_JOB_RETENTION_S``). A claim is ``claimed_by`` (a replica's
    id) until ``lease_until``; a replica renews its leases while it works.
    """

    id: str
    kind: str
    payload_json: str
    deadline_s: float
    created_at: datetime
    replanned_from: str | None = None
    state: str = "queued"
    claimed_by: str | None = None
    problem_json: str | None = None


class StoreError(Exception):
    """A store failure; ``str()`` is a sentence for an operator."""


class StoreReadOnly(StoreError):
    pass


class StoreFull(StoreError):
    pass


class StoreUnavailable(StoreError):
    pass


def health_of(error: StoreError) -> StoreHealth:
    """The health a store reports once a call failed with ``error``."""
    if isinstance(error, StoreReadOnly):
        return "read_only"
    if isinstance(error, StoreFull):
        return "full"
    return "unavailable"


class PlanStore(Protocol):
    def put(self, record: PlanRecord) -> None:
        """Store a plan durably (committed before it returns), or raise ``StoreError``."""
        ...

    def get(self, plan_id: str) -> PlanRecord | None: ...

    def list(
        self,
        *,
        limit: int,
        before: tuple[datetime, str] | None = None,
        since: datetime | None = None,
        until: datetime | None = None,
        status: str | None = None,
        stored_after: int | None = None,
    ) -> list[PlanRecord]:
        """Newest first; ``before`` is the (created_at, id) of the last item of the page before.

        With ``stored_after``: the plans stored after the one with that ``seq``, in
        the order they were stored (``seq`` ascending): what a poller syncs from.
        """
        ...

    def find_reusable(self, request_key: str) -> PlanRecord | None:
        """The newest stored plan with this ``request_key`` (plan JSON included), or None."""
        ...

    def delete(self, plan_id: str) -> bool: ...

    def count(self) -> int: ...

    def health(self) -> StoreHealth: ...

    def close(self) -> None: ...

    # The job queue lives in the same database as the plans: a job's plan is
    # stored and the job deleted in one transaction, so a poller always finds
    # one of the two, and a job whose claim was lost stores nothing.

    def add_job(self, job: JobRecord, replica: str, lease_s: float) -> None:
        """Store an accepted job, claimed by ``replica`` (committed before it returns)."""
        ...

    def get_job(self, job_id: str) -> JobRecord | None: ...

    def claim_jobs(self, replica: str, lease_s: float, limit: int) -> builtins.list[JobRecord]:
        """Claim up to ``limit`` unfinished jobs nobody holds (never claimed, released, or
        their lease expired), oldest first; none is given to two replicas."""
        ...

    def renew_leases(self, replica: str, states: dict[str, str], lease_s: float) -> set[str]:
        """Extend the leases of ``replica``'s jobs (id -> state now); the ids still held."""
        ...

    def release_job(self, job_id: str, replica: str) -> None:
        """Give a claimed job back to the queue (a replica stopping before it ran)."""
        ...

    def finish_job(self, job_id: str, replica: str, record: PlanRecord) -> bool:
        """Store the job's plan and delete the job, if ``replica`` still holds it; else
        store nothing and answer False (another replica took it over)."""
        ...

    def fail_job(self, job_id: str, replica: str, problem_json: str, keep_s: float) -> bool:
        """Mark the held job failed with its problem, kept ``keep_s`` for pollers."""
        ...

    def delete_job(self, job_id: str) -> bool:
        """Remove a job (cancelled before it ran); False if there was none."""
        ...
