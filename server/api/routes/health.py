"""``/healthz`` (the process answers), ``/readyz`` (it can plan now), ``/metrics``."""

from __future__ import annotations

from fastapi import APIRouter, Request, Response
from prometheus_client import CONTENT_TYPE_LATEST, generate_latest

from schemas import Health, Readiness, WorkerStatus
from server.api.deps import MetricsDep, PoolDep, StoreDep
from server.core.problems import ServiceError, problem_response, responses

router = APIRouter(tags=["health"])

VERSION = "0.1.0"


@router.get("/healthz", response_model=Health, summary="Liveness: the process answers")
async def healthz() -> Health:
    return Health(version=VERSION)


@router.get(
    "/readyz",
    response_model=Readiness,
    responses=responses(503),
    summary="Readiness: solvers built and the store writable",
)
async def readyz(request: Request, pool: PoolDep, store: StoreDep) -> Response:
    status = pool.status()
    solvers = getattr(request.app.state, "solvers", None)
    store_health = store.health()
    ready = status.ready and store_health == "ok"
    detail = status.detail if store_health == "ok" else f"{status.detail}; store {store_health}"
    readiness = Readiness(
        ready=ready,
        workers_ready=status.workers_ready,
        workers=[
            WorkerStatus(
                slot=i,
                state=w.state,
                plans_solved=w.plans_solved,
                restarts=w.restarts,
                note=w.note,
            )
            for i, w in enumerate(status.workers)
        ],
        queue_depth=status.queue_depth,
        queue_limit=status.queue_limit,
        store=store_health,
        detail=detail,
        solvers=None if solvers is None else solvers.report(),
    )
    body = readiness.model_dump(mode="json")
    if ready:
        return Response(
            Readiness.model_validate(body).model_dump_json(), media_type="application/json"
        )
    # Not ready is a 503 problem like any other, with the figures as an extension member.
    error = ServiceError(
        503,
        f"not ready: {detail}",
        title="Not ready",
        slug="not-ready",
        headers={"Retry-After": "2"},
        extensions={"readiness": body},
    )
    return problem_response(error, "/readyz")


@router.get("/metrics", include_in_schema=False)
async def metrics(metrics: MetricsDep) -> Response:
    return Response(generate_latest(metrics.registry), media_type=CONTENT_TYPE_LATEST)
