"""Reading a stored plan or DEM for a route: a missing one is a 404, a failing store a 503."""

from __future__ import annotations

from starlette.concurrency import run_in_threadpool

from server.core.problems import ServiceError
from server.jobs import store_problem
from server.store import PlanRecord, PlanStore, StoreError, TerrainRecord, TerrainStore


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


async def load_terrain(store: TerrainStore, terrain_id: str) -> TerrainRecord:
    """The DEM's metadata (not its file)."""
    try:
        record = await run_in_threadpool(store.get_terrain, terrain_id)
    except StoreError as exc:
        raise store_problem(exc) from None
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
