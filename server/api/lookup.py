"""Reading a stored plan for a route: a missing plan is a 404, a failing store a 503."""

from __future__ import annotations

from starlette.concurrency import run_in_threadpool

from server.core.problems import ServiceError
from server.jobs import store_problem
from server.store import PlanRecord, PlanStore, StoreError


async def load_record(store: PlanStore, plan_id: str) -> PlanRecord:
    try:
        record = await run_in_threadpool(store.get, plan_id)
    except StoreError as exc:
        raise store_problem(exc) from None
    if record is None:
        raise ServiceError(
            404,
            f"there is no plan {plan_id}: it was never made, or it was deleted",
            title="Plan not found",
            slug="plan-not-found",
        )
    return record
