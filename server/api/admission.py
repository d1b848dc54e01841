"""What a plan request must pass before it may take a worker: deadline, nodes, its DEM, physics.

These checks are cheap and run in the service process, so a request the
planner would refuse never waits in the queue or ties up a solver.
"""

from __future__ import annotations

from typing import Protocol

from starlette.concurrency import run_in_threadpool

from planner import ScenarioError, check_request
from schemas import FieldError, PlanRequest
from server.api.lookup import store_call
from server.core.config import Settings
from server.core.problems import scenario_problem, validation_problem
from server.job_terrains import UnknownDem
from server.jobs import store_problem
from server.store import StoreHealth, StoreReadOnly, TerrainStore


class _Healthy(Protocol):
    def health(self) -> StoreHealth: ...


def require_writable(store: _Healthy) -> None:
    """Refuse at once a plan (a DEM, a flight) that could not be stored: no work for nothing."""
    if store.health() == "read_only":
        raise store_problem(
            StoreReadOnly(
                "the plan store is read-only, so no new plan or DEM can be kept; make the data "
                "directory writable (FIREDROP_DATA_DIR) and restart the service. Stored "
                "plans and DEMs can still be read"
            )
        )


def resolve_deadline(deadline_s: float | None, settings: Settings) -> float:
    if deadline_s is None:
        return settings.default_deadline_s
    if deadline_s > settings.max_deadline_s:
        raise validation_problem(
            [
                FieldError(
                    loc="deadline_s",
                    message=f"must be at most {settings.max_deadline_s:g} s on this service "
                    "(FIREDROP_MAX_DEADLINE_S), so that no plan ties up a worker for long",
                    value=deadline_s,
                    limit=settings.max_deadline_s,
                )
            ]
        )
    return deadline_s


def _node_count(request: PlanRequest) -> tuple[int, str]:
    nodes = request.nodes
    gradual = request.payload.release.model != "immediate"
    total = nodes.approach + nodes.recovery + (nodes.release if gradual else 0)
    terms = "approach + release + recovery" if gradual else "approach + recovery"
    return total, terms


async def check_dem(request: PlanRequest, store: TerrainStore) -> None:
    """Refuse (422 at ``environment.terrain.dem_id``) a request naming a DEM not kept."""
    dem_id = request.environment.terrain.dem_id
    if dem_id is None:
        return
    if await store_call(store.get_terrain, dem_id) is None:
        raise UnknownDem(dem_id)


async def check_scenario(request: PlanRequest, settings: Settings) -> None:
    """Refuse, with 422 naming the field, what is too big or physically impossible."""
    total, terms = _node_count(request)
    if total > settings.max_nodes_total:
        raise validation_problem(
            [
                FieldError(
                    loc="nodes",
                    message=f"{terms} = {total} nodes; this service takes at most "
                    f"{settings.max_nodes_total} (FIREDROP_MAX_NODES_TOTAL). Fewer nodes solve "
                    "faster and still verify",
                    value=total,
                    limit=settings.max_nodes_total,
                )
            ]
        )
    try:
        await run_in_threadpool(check_request, request)
    except ScenarioError as exc:
        raise scenario_problem(exc.loc, exc.message, exc.value, exc.limit) from None
