"""The sortie board: each accepted sortie, from its layout to its assembled answer.

A sortie is laid out when it is posted (``sortie.lay_out``: the targets, the routes,
every drop's plan request; a refusal is a 422 before anything is stored), stored with
a plan id for every drop, and tended by the replica that holds its lease: it hands
each drop to the job board as a plain plan job under that id (the pool plans them in
parallel; a full queue is waited out), waits until every drop's plan is stored or has
failed, assembles the answer (``sortie.assemble``) and stores it. A replica that dies
leaves the lease to run out; another claims the sortie and does the same, finding its
drops stored or queued (the job queue finishes those), and submitting the rest.
"""

from __future__ import annotations

import asyncio
import json
import logging
import uuid
from datetime import UTC, datetime
from typing import Any, cast

from pydantic import ValidationError
from starlette.concurrency import run_in_threadpool

import schemas
from server.core.problems import ServiceError
from server.job_problems import problem_json
from server.jobs import JobBoard, store_problem
from server.store import PlanStore, SortieRecord, SortieStore, StoreError
from sortie import DropOutcome, Layout, SortieInputError, assemble, lay_out, outcome_of

log = logging.getLogger("firedrop.server")

POLL_S = 0.3
"""How often a tending replica looks for its drops' plans in the store."""


def input_problem(exc: SortieInputError) -> ServiceError:
    error = schemas.FieldError(
        loc=exc.loc,
        message=exc.message,
        value=schemas.json_safe(exc.value),
        limit=schemas.json_safe(exc.limit),
    )
    return ServiceError(422, f"{exc.loc} {exc.message}", slug="invalid-request", errors=[error])


def sortie_location(sortie_id: str) -> str:
    return f"/v1/sorties/{sortie_id}"


class SortieBoard:
    """Accepts sorties, tends them to their answer, claims those nobody tends."""

    def __init__(self, jobs: JobBoard, store: PlanStore, lease_s: float = 30.0):
        self._jobs = jobs
        self._store = store
        self._sorties = cast(SortieStore, store)  # Both stores keep sorties beside the plans.
        self._lease_s = lease_s
        self._tended: dict[str, asyncio.Task] = {}
        self._loop_task: asyncio.Task | None = None

    async def submit(self, request: schemas.SortieRequest, deadline_s: float) -> SortieRecord:
        """Lay out and store a sortie, and start tending it; raises ``ServiceError``."""
        try:
            layout = await run_in_threadpool(lay_out, request)
        except SortieInputError as exc:
            raise input_problem(exc) from None
        stored = {
            **layout.to_dict(),
            "plan_ids": [uuid.uuid4().hex for _ in layout.drops],
            "deadline_s": deadline_s,
        }
        record = SortieRecord(
            uuid.uuid4().hex,
            datetime.now(UTC),
            "running",
            request.model_dump_json(),
            json.dumps(stored),
        )
        try:
            await run_in_threadpool(
                self._sorties.add_sortie, record, self._jobs.replica, self._lease_s
            )
        except StoreError as exc:
            raise store_problem(exc) from None
        self._tend(record, layout)
        return record

    async def lookup(self, sortie_id: str) -> tuple[SortieRecord | None, int]:
        """The sortie's row and how many of its drops are planned."""
        try:
            record = await run_in_threadpool(self._sorties.get_sortie, sortie_id)
            if record is None or record.state != "running":
                return record, 0
            ids = json.loads(record.layout_json)["plan_ids"]
            return record, await run_in_threadpool(self._sorties.count_stored, ids)
        except StoreError as exc:
            raise store_problem(exc) from None

    def start(self) -> None:
        self._loop_task = asyncio.get_running_loop().create_task(self._tend_loop())

    async def stop(self) -> None:
        tasks = [t for t in (self._loop_task, *self._tended.values()) if t is not None]
        for task in tasks:
            task.cancel()
        await asyncio.gather(*tasks, return_exceptions=True)

    def _tend(self, record: SortieRecord, layout: Layout | None = None) -> None:
        task = asyncio.get_running_loop().create_task(self._complete(record, layout))
        self._tended[record.id] = task
        task.add_done_callback(lambda _: self._tended.pop(record.id, None))

    async def _tend_loop(self) -> None:
        """Renew the leases of the sorties tended here; claim those whose lease ran out."""
        period = min(1.0, self._lease_s / 3)
        while True:
            try:
                ids = list(self._tended)
                if ids:
                    await run_in_threadpool(
                        self._sorties.renew_sorties, self._jobs.replica, ids, self._lease_s
                    )
                claimed = await run_in_threadpool(
                    self._sorties.claim_sorties, self._jobs.replica, self._lease_s, 4
                )
                for record in claimed:
                    if record.id not in self._tended:
                        log.info("sortie %s taken up: its lease had run out", record.id)
                        self._tend(record)
            except StoreError as exc:
                log.warning("sorties: %s", exc)
            await asyncio.sleep(period)

    async def _complete(self, record: SortieRecord, layout: Layout | None) -> None:
        stored = json.loads(record.layout_json)
        request = schemas.SortieRequest.model_validate_json(record.request_json)
        try:
            if layout is None:
                layout = await run_in_threadpool(lay_out, request, stored)
            ids: list[str] = stored["plan_ids"]
            for drop, plan_id in zip(layout.drops, ids, strict=True):
                await self._hand_over(plan_id, drop.request, float(stored["deadline_s"]))
            found = await asyncio.gather(*(self._outcome(plan_id) for plan_id in ids))
            outcomes = dict(enumerate(found))
            sortie = await run_in_threadpool(self._answer, record, layout, outcomes)
            await run_in_threadpool(
                self._sorties.finish_sortie, record.id, self._jobs.replica, "done", sortie, None
            )
        except asyncio.CancelledError:
            raise
        except Exception as exc:  # Never leave a sortie running for ever: fail it by name.
            log.exception("sortie %s failed", record.id)
            error = ServiceError(500, f"the sortie failed: {exc}; see the log", slug="internal")
            try:
                await run_in_threadpool(
                    self._sorties.finish_sortie,
                    record.id,
                    self._jobs.replica,
                    "failed",
                    None,
                    problem_json(error),
                )
            except StoreError:
                pass  # Its lease runs out and another replica tries again.

    def _answer(
        self, record: SortieRecord, layout: Layout, outcomes: dict[int, DropOutcome]
    ) -> str:
        sortie = assemble(layout, outcomes)
        sortie.update(id=record.id, created_at=record.created_at.isoformat())
        elapsed = (datetime.now(UTC) - record.created_at).total_seconds() * 1e3
        sortie["timings"]["total_ms"] = elapsed
        try:
            return schemas.Sortie.model_validate(sortie).model_dump_json()
        except ValidationError as exc:  # A bug: say so rather than store a broken answer.
            raise RuntimeError(f"the assembled sortie breaks the contract: {exc}") from None

    async def _hand_over(self, plan_id: str, request: schemas.PlanRequest, deadline: float) -> None:
        """Queue a drop's plan job unless it is stored or queued already; a full queue is
        waited out (the sortie's drops go in as workers free up)."""
        if await run_in_threadpool(self._store.get_job, plan_id) is not None:
            return
        if await run_in_threadpool(self._sorties.count_stored, [plan_id]):
            return
        payload: dict[str, Any] = {"request": request.model_dump(mode="json")}
        while True:
            try:
                await self._jobs.submit("plan", payload, deadline, job_id=plan_id)
                return
            except ServiceError as exc:
                if exc.status != 503:
                    raise
                await asyncio.sleep(float(exc.headers.get("Retry-After", "1")))

    async def _outcome(self, plan_id: str) -> DropOutcome:
        """Wait for one drop's plan: stored (its status), or its job failed (its reason)."""
        while True:
            job = await self._jobs.lookup(plan_id)
            if job is not None and job.state == "failed" and job.error is not None:
                return DropOutcome(plan_id, None, "failed", job.error.detail)
            if job is None:
                record = await run_in_threadpool(self._store.get, plan_id)
                if record is not None:
                    return outcome_of(plan_id, json.loads(record.plan_json), None)
                return DropOutcome(plan_id, None, "failed", "its plan was deleted")
            await asyncio.sleep(POLL_S)
