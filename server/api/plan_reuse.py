"""Answering a plan request from the store: the solve of an identical request, no worker.

A hit is a new plan of its own (its own id, ``created_at``, the operator's
request with their ``name``, timings of the answer: no queue, no solve) that
carries the stored plan's solution, so one operator's DELETE or listing never
touches another's plan. ``REUSED_FROM_HEADER`` names the plan that was solved.

A request identical to one being solved now in this process waits for that solve
(:class:`SolvesInFlight`) and is answered from the store: a burst of repeats takes one
worker, not one each.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import logging
import time
import uuid
from collections.abc import Iterator
from datetime import UTC, datetime
from typing import Any

import pydantic_core
from fastapi import Response
from pydantic import TypeAdapter
from starlette.concurrency import run_in_threadpool

from server.core.metrics import Metrics
from server.jobs import store_problem
from server.store import PlanRecord, PlanStore, StoreError

log = logging.getLogger("firedrop.server")

REUSED_FROM_HEADER = "Firedrop-Reused-From"
"""Response header of a plan answered from the store: the id of the plan that was solved."""

REUSED_FROM_DESCRIPTION = (
    "Set when the plan was answered from the store, without a solve: the id of the stored "
    "plan of an identical request whose solution this plan carries (docs/service.md, "
    '"Identical requests"). Absent when a worker solved it. Ask with reuse=false for a fresh solve'
)

_TIME = TypeAdapter(datetime)


# pydantic-core's JSON: a stored plan is about 200 kB, and json.loads plus json.dumps of
# it were half of a hit's time (bench/README.md, the store ceiling). The standard library
# takes what pydantic-core refuses: an escaped lone surrogate, which no request passes
# now (server/api/json_body.py) but a plan stored by an older version may hold.
def _loads(text: str) -> dict[str, Any]:
    try:
        return pydantic_core.from_json(text)
    except ValueError:
        return json.loads(text)


def _dumps(plan: dict[str, Any]) -> str:
    try:
        return pydantic_core.to_json(plan).decode()
    except pydantic_core.PydanticSerializationError:
        return json.dumps(plan, separators=(",", ":"))


def copied_plan(
    source: PlanRecord, request: dict[str, Any], plan_id: str, created_at: datetime
) -> dict[str, Any]:
    """The source's plan as a new plan: this id, time and request, answered in no time."""
    plan = _loads(source.plan_json)
    plan.update(
        id=plan_id,
        # The same JSON form the job board's validated plans have.
        created_at=_TIME.dump_python(created_at, mode="json"),
        request=request,
        replanned_from=None,
        timings={"queue_ms": 0.0, "solve_ms": 0.0, "total_ms": 0.0},
    )
    return plan


def _copy(source: PlanRecord, request: dict[str, Any], key: str, started: float) -> PlanRecord:
    plan_id, created_at = uuid.uuid4().hex, datetime.now(UTC)
    plan = copied_plan(source, request, plan_id, created_at)
    total_ms = (time.monotonic() - started) * 1e3
    plan["timings"]["total_ms"] = total_ms
    return PlanRecord(
        id=plan_id,
        created_at=created_at,
        status=source.status,
        reason=source.reason,
        heading_deg=source.heading_deg,
        miss_distance_m=source.miss_distance_m,
        release_model=source.release_model,
        wall_ms=source.wall_ms,
        queue_ms=0.0,
        solve_ms=0.0,
        total_ms=total_ms,
        replanned_from=None,
        plan_json=_dumps(plan),
        # The copy answers repeats too: deleting the solved plan leaves the solve reusable.
        request_key=key,
        reused_from=source.reused_from or source.id,
    )


def _find_and_store(
    store: PlanStore, request: dict[str, Any], key: str, started: float
) -> PlanRecord | None:
    """In one thread-pool call: the look-up, the copy and its durable write."""
    source = store.find_reusable(key)
    if source is None:
        return None
    record = _copy(source, request, key, started)
    store.put(record)
    return record


async def answer_from_store(
    store: PlanStore, metrics: Metrics, request: dict[str, Any], key: str
) -> Response | None:
    """201 with a new plan carrying a stored solve of ``key``, or None on a miss.

    A store that fails here is the request's answer (503/507), as it would be
    for a solved plan that could not be stored.
    """
    started = time.monotonic()
    try:
        record = await run_in_threadpool(_find_and_store, store, request, key, started)
    except StoreError as exc:
        raise store_problem(exc) from None
    if record is None:
        return None
    metrics.reused.inc()
    metrics.plans.labels(record.status).inc()
    log.info(
        "plan %s answered from the store with the solve of plan %s",
        record.id,
        record.reused_from,
        extra={"fields": {"plan_id": record.id, "reused_from": record.reused_from}},
    )
    return Response(
        record.plan_json,
        status_code=201,
        media_type="application/json",
        headers={"Location": f"/v1/plans/{record.id}", REUSED_FROM_HEADER: str(record.reused_from)},
    )


class SolvesInFlight:
    """The request keys this process is solving now, each with the event its solve's end
    sets: the answer of an identical request that arrives meanwhile is that solve."""

    def __init__(self) -> None:
        self._ends: dict[str, asyncio.Event] = {}

    def __len__(self) -> int:
        return len(self._ends)

    @contextlib.contextmanager
    def solving(self, key: str) -> Iterator[None]:
        """Mark ``key`` as being solved for the block's duration (the leader's answer)."""
        end = asyncio.Event()
        self._ends[key] = end
        try:
            yield
        finally:
            end.set()
            if self._ends.get(key) is end:
                del self._ends[key]

    async def wait(self, key: str) -> bool:
        """Wait for the solve of ``key`` in flight, if any; whether there was one.

        Bounded by the leader's own answer, which the pool's kill bounds."""
        end = self._ends.get(key)
        if end is None:
            return False
        await end.wait()
        return True


async def answer_repeat(
    store: PlanStore,
    metrics: Metrics,
    in_flight: SolvesInFlight,
    request: dict[str, Any],
    key: str,
) -> Response | None:
    """:func:`answer_from_store`, after the identical solve in flight if there is one;
    None: this request is to be solved (a plan that is not reusable is solved again)."""
    answered = await answer_from_store(store, metrics, request, key)
    if answered is None and await in_flight.wait(key):
        answered = await answer_from_store(store, metrics, request, key)
    return answered
