"""Build the FastAPI app (``create_app``) and run it under uvicorn (``run``).

``firedrop serve --host H --port P`` calls ``run``. It refuses to bind a
non-loopback address without API keys unless FIREDROP_ALLOW_UNAUTHENTICATED
is true, and says in the log when the service runs without keys.
"""

from __future__ import annotations

import asyncio
import logging
import sys
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import Any

from fastapi import FastAPI
from fastapi.middleware.cors import CORSMiddleware
from fastapi_offline import FastAPIOffline
from pydantic import ValidationError

from schemas.service.logs import configure as configure_logging
from server.api.plan_reuse import SolvesInFlight
from server.api.routes import envelope, flights, health, plans, sorties, terrains, trajectory
from server.background_compile import CompileProgress, compile_in_background
from server.core import problems
from server.core.access_log import AccessLog
from server.core.config import Settings, is_loopback
from server.core.connections import (
    FDS_PER_WORKER,
    ConnectionOverflow,
    FloodFilter,
    RateLimitedWarning,
    backlog_for,
    connection_limits,
    descriptor_limit,
    descriptors_open,
    quiet_accept_errors,
)
from server.core.http_protocol import Connections, protocol_with
from server.core.metrics import Metrics
from server.core.middleware import AllowedHosts, BodyLimit, RequestMetrics
from server.jobs import JobBoard
from server.pool import SolverPool
from server.pool.factory import make_pool
from server.sorties import SortieBoard
from server.store import PlanStore, StoreError
from server.store.factory import describe_store, open_store

log = logging.getLogger("firedrop.server")

DESCRIPTION = """\
Plans the aggressive dive-release-recover payload drop of a firefighting
multicopter, and keeps every plan. Writes need an API key (`X-API-Key` or
`Authorization: Bearer`) when the service has keys. Every error is an RFC 9457
`application/problem+json` naming the field to change.
"""


LOOPBACK_HOSTS = ["localhost", "127.0.0.1", "[::1]"]


def allowed_hosts(settings: Settings, bind_host: str | None) -> list[str] | None:
    """Host header values to serve: configured ones, the loopback names on loopback, else any."""
    if settings.allowed_hosts:
        return settings.allowed_hosts
    if bind_host is not None and is_loopback(bind_host):
        return sorted({*LOOPBACK_HOSTS, bind_host.lower()})
    return None


def create_app(
    settings: Settings | None = None,
    store: PlanStore | None = None,
    bind_host: str | None = None,
    connections: Connections | None = None,
) -> FastAPI:
    """The app, with its store, solver pool and job board started by the lifespan.

    ``bind_host`` is the address ``run`` binds: on loopback only the loopback
    names are served (``FIREDROP_ALLOWED_HOSTS`` overrides it). ``connections`` are
    ``run``'s, capped by the lifespan once the service's own descriptors are open.
    """
    settings = settings or Settings()
    metrics = Metrics()
    warnings = connections.warnings if connections else RateLimitedWarning(log)

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        plan_store = store or open_store(settings)
        pool = make_pool(settings, lambda reason: metrics.worker_restarts.labels(reason).inc())
        metrics.watch(pool.queue_depth, pool.workers_ready)
        await pool.start()
        if connections is not None:
            _cap_connections(connections, settings)
        asyncio.get_running_loop().set_exception_handler(quiet_accept_errors(warnings))
        announcer = asyncio.create_task(_announce_ready(app, pool, settings.worker_count))
        app.state.solvers = CompileProgress()
        if settings.background_compile:
            compiler = asyncio.create_task(compile_in_background(progress=app.state.solvers))
        else:
            compiler = None
            app.state.solvers.state = "off"
        app.state.store = plan_store
        app.state.pool = pool
        app.state.jobs = JobBoard(
            pool, plan_store, metrics, settings.job_retention_s, lease_s=settings.job_lease_s
        )
        app.state.jobs.start()  # Takes up unfinished jobs once the workers are ready.
        app.state.sorties = SortieBoard(app.state.jobs, plan_store, settings.job_lease_s)
        app.state.sorties.start()  # Takes up the sorties nobody tends.
        _log_started(plan_store, settings)
        try:
            yield
        finally:
            announcer.cancel()
            if compiler is not None:
                compiler.cancel()
                await asyncio.gather(compiler, return_exceptions=True)
            await stop_work(app)
            plan_store.close()

    # Swagger UI and ReDoc from the assets fastapi-offline installs: /docs and /redoc
    # work on a field laptop with no internet (FastAPI's default loads them from a CDN).
    app = FastAPIOffline(
        title="firedrop planning service",
        version=health.VERSION,
        description=DESCRIPTION,
        lifespan=lifespan,
    )
    app.state.settings = settings
    app.state.metrics = metrics
    # Exports are CPU-bound and large: this many at once, so others' plans are not starved.
    app.state.exports = asyncio.Semaphore(settings.max_exports)
    # Repeats of a request being solved wait for it (server.api.plan_reuse).
    app.state.in_flight = SolvesInFlight()
    problems.install(app)
    for module in (plans, flights, sorties, trajectory, terrains, envelope, health):
        app.include_router(module.router)
    _document_limits(app, settings)

    _add_middleware(app, settings, metrics, bind_host, warnings)
    return app


def _log_started(plan_store: PlanStore, settings: Settings) -> None:
    """One line: the store, its plans and health, the workers and the queue's limit."""
    try:
        stored = str(plan_store.count())
    except StoreError as exc:
        stored = f"unknown: {exc}"
    log.info(
        "plan store %s (%s plans, %s); %d solver workers, queue limit %d",
        describe_store(settings),
        stored,
        plan_store.health(),
        settings.worker_count,
        settings.queue_capacity,
    )


def _cap_connections(connections: Connections, settings: Settings) -> None:
    """The connection cap within this process's descriptor limit (the workers' own
    descriptors counted, started or not)."""
    in_use = descriptors_open() + FDS_PER_WORKER * settings.worker_count
    limits = connection_limits(settings.max_connections, descriptor_limit(), in_use)
    connections.limits = limits
    if limits.serve < settings.max_connections:
        log.warning(
            "serving at most %d connections, not FIREDROP_MAX_CONNECTIONS=%d: the descriptor "
            "limit (ulimit -n) is %d and the service uses %d; raise the limit for more",
            limits.serve,
            settings.max_connections,
            limits.descriptors,
            in_use,
        )


def _add_middleware(
    app: FastAPI,
    settings: Settings,
    metrics: Metrics,
    bind_host: str | None,
    warnings: RateLimitedWarning,
) -> None:
    """The middleware, outermost last: metrics see every answer, the body cap runs
    before parsing."""
    app.add_middleware(
        BodyLimit,
        max_bytes=settings.max_body_bytes,
        timeout_s=settings.body_timeout_s,
        caps=terrains.upload_cap(settings),
    )
    if settings.cors_origins:
        app.add_middleware(
            CORSMiddleware,
            allow_origins=settings.cors_origins,
            allow_methods=["GET", "POST", "DELETE"],
            allow_headers=["Content-Type", "X-API-Key", "Authorization"],
            expose_headers=["Location", "Retry-After"],
        )
    hosts = allowed_hosts(settings, bind_host)
    if hosts is not None:
        app.add_middleware(AllowedHosts, hosts=hosts)
    # Inside the metrics and the log: a request past the connection cap is counted there.
    app.add_middleware(ConnectionOverflow, warnings=warnings)
    app.add_middleware(RequestMetrics, metrics=metrics)
    app.add_middleware(AccessLog)  # outermost: one line per request, whatever answered it


async def stop_work(app: FastAPI) -> None:
    """Take no more work and give back what there is: claiming stops, the pool gives every
    queued and running job back to the store (its next claimant finishes it), and each
    client waiting on one is answered 503 with the job's id and Location. Called as a
    stop begins (``StoppingServer``), and again by the lifespan (then a no-op)."""
    jobs: JobBoard | None = getattr(app.state, "jobs", None)
    if jobs is None:
        return
    await jobs.stop_claiming()
    board: SortieBoard | None = getattr(app.state, "sorties", None)
    if board is not None:
        await board.stop()  # Their leases run out; whoever runs next takes them up.
    held = jobs.held()
    await app.state.pool.close()
    await jobs.drain()
    if held:
        log.info("stopping: %d accepted jobs given back to the queue", held)


async def _announce_ready(app: FastAPI, pool: SolverPool, workers: int) -> None:
    """Log the ready banner once, when every worker has built its solvers."""
    while pool.workers_ready() < workers:
        await asyncio.sleep(0.2)
    url = getattr(app.state, "public_url", None)
    log.info(
        "firedrop service ready%s",
        f": {url}/docs" if url else "",
        extra={"fields": {"url": url, "workers": workers}},
    )


def _document_limits(app: FastAPI, settings: Settings) -> None:
    """Put this service's own limits into its OpenAPI document (``deadline_s`` at most
    ``FIREDROP_MAX_DEADLINE_S``), so a request valid by the document is one it takes."""
    build = app.openapi

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            document = build()
            for operations in document.get("paths", {}).values():
                for operation in operations.values():
                    for parameter in operation.get("parameters", []):
                        if parameter.get("name") == "deadline_s":
                            for member in parameter["schema"].get("anyOf", [parameter["schema"]]):
                                if member.get("type") == "number":
                                    member["maximum"] = settings.max_deadline_s
            app.openapi_schema = document
        return app.openapi_schema

    app.openapi = openapi  # type: ignore[method-assign]


def check_exposure(settings: Settings, host: str) -> str | None:
    """Why this bind must not start, or None. Logs that the demo runs without keys."""
    if settings.api_keys:
        log.info("API keys configured: %d; writes need one", len(settings.api_keys))
        return None
    if not is_loopback(host) and not settings.allow_unauthenticated:
        return (
            f"refusing to serve on {host} without API keys: anyone who can reach it could "
            "plan and delete. Set FIREDROP_API_KEYS=key1,key2 (or, on a closed network "
            "only, FIREDROP_ALLOW_UNAUTHENTICATED=true)"
        )
    log.warning(
        "running WITHOUT API keys on %s: anyone who can reach it can plan and delete. "
        "Fine for the local demo; set FIREDROP_API_KEYS for anything else",
        host,
    )
    return None


def run(host: str = "127.0.0.1", port: int = 8000) -> int:
    """Serve until interrupted; the exit code for ``firedrop serve``."""
    try:
        settings = Settings()
    except ValidationError as exc:
        for err in exc.errors():
            name = "FIREDROP_" + "_".join(str(p) for p in err["loc"]).upper()
            print(f"firedrop serve: {name}: {err['msg']}", file=sys.stderr)
        return 2
    configure_logging(settings.log_level)
    refusal = check_exposure(settings, host)
    if refusal:
        log.error("%s", refusal)
        return 2
    try:
        store = open_store(settings)
    except StoreError as exc:
        log.error("cannot open the plan store: %s", exc)
        return 1

    import uvicorn

    from server.core.stopping import StoppingServer

    connections = Connections(settings.max_connections, RateLimitedWarning(log))
    logging.getLogger("uvicorn.error").addFilter(FloodFilter(connections.warnings))
    app = create_app(settings, store, bind_host=host, connections=connections)
    app.state.public_url = f"http://{'127.0.0.1' if host in ('0.0.0.0', '::') else host}:{port}"
    config = uvicorn.Config(
        app,
        host=host,
        port=port,
        log_level=settings.log_level.lower(),
        # Uvicorn's loggers go through schemas.service.logs; its access lines are AccessLog's.
        log_config=None,
        access_log=False,
        timeout_graceful_shutdown=15,
        server_header=False,
        # Bounded connections: headers and bodies on a clock, idle ones closed, a cap.
        http=protocol_with(settings.header_timeout_s, settings.max_header_bytes, connections),
        h11_max_incomplete_event_size=settings.max_header_bytes,
        timeout_keep_alive=int(max(1, settings.keep_alive_s)),
        # The cap is server.core.connections' (within the descriptor limit, the probes
        # answered past it); uvicorn's own would answer text/plain 503 to everything.
        limit_concurrency=None,
        backlog=backlog_for(descriptor_limit()),
    )
    server = StoppingServer(config, lambda: stop_work(app))
    try:
        server.run()
    except SystemExit as exc:  # uvicorn exits this way when it cannot bind.
        return int(exc.code or 1)
    except KeyboardInterrupt:
        # uvicorn re-raises Ctrl-C after its graceful shutdown: that is a clean stop.
        log.info("stopped")
        return 0
    finally:
        store.close()
    return 0 if server.started else 1
