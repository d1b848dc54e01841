"""Reading the store for a route: off the event loop, a failing store a 503 (or 507), a
missing plan or DEM a 404."""

from __future__ import annotations

from collections.abc import Callable
from typing import ParamSpec, TypeVar

from starlette.concurrency import run_in_threadpool

from server.core.problems import ServiceError
from server.jobs import store_problem
from server.store import PlanRecord, PlanStore, StoreError, TerrainRecord, TerrainStore

P = ParamSpec("P")
T = TypeVar("T")


async def store_call(call: Callable[P, T], *args: P.args, **kwargs: P.kwargs) -> T:
    """``call`` in the thread pool; a ``StoreError`` becomes the problem it answers as."""
    try:
        return await run_in_threadpool(call, *args, **kwargs)
    except StoreError as exc:
        raise store_problem(exc) from None


async def load_record(store: PlanStore, plan_id: str) -> PlanRecord:
    record = await store_call(store.get, plan_id)
    if record is None:
        raise ServiceError(
            404,
            f"there is no plan {plan_id}: it was never made, or it was deleted",
            title="Plan not found",
            slug="plan-not-found",
        )
    return record


async def load_terrain(store: TerrainStore, terrain_id: str) -> TerrainRecord:
    """The DEM's metadata (not its file)."""
    record = await store_call(store.get_terrain, terrain_id)
    if record is None:
        raise terrain_not_found(terrain_id)
    return record


def terrain_not_found(terrain_id: str) -> ServiceError:
    return ServiceError(
        404,
        f"there is no DEM {terrain_id}: it was never uploaded, or it was deleted "
        "(GET /v1/terrains lists those kept)",
        title="DEM not found",
        slug="terrain-not-found",
    )
