"""The routes' dependencies as ``Annotated`` aliases: settings, store (its plans, its DEMs
and its flights), jobs, pool, API key, the solves in flight."""

from __future__ import annotations

import hmac
from collections.abc import Mapping
from typing import Annotated, Protocol

from fastapi import Depends, Request, Security
from fastapi.security import APIKeyHeader, HTTPAuthorizationCredentials, HTTPBearer

from server.api.plan_reuse import SolvesInFlight
from server.core.config import Settings
from server.core.metrics import Metrics
from server.core.problems import ServiceError
from server.jobs import JobBoard
from server.pool import SolverPool
from server.store import FlightStore, PlanStore, SortieStore, StoreHealth, TerrainStore


def _settings(request: Request) -> Settings:
    return request.app.state.settings


def _store(request: Request) -> PlanStore:
    return request.app.state.store


def _terrains(request: Request) -> TerrainStore:
    return request.app.state.store  # The same store: DEMs live beside the plans.


class FlightPlanStore(FlightStore, SortieStore, Protocol):
    """What the flights' routes need: the flights, and whether a plan is stored."""

    def health(self) -> StoreHealth: ...


def _flights(request: Request) -> FlightPlanStore:
    return request.app.state.store  # The same store: flights live with their plans.


def _jobs(request: Request) -> JobBoard:
    return request.app.state.jobs


def _pool(request: Request) -> SolverPool:
    return request.app.state.pool


def _metrics(request: Request) -> Metrics:
    return request.app.state.metrics


def _in_flight(request: Request) -> SolvesInFlight:
    return request.app.state.in_flight


SettingsDep = Annotated[Settings, Depends(_settings)]
StoreDep = Annotated[PlanStore, Depends(_store)]
TerrainStoreDep = Annotated[TerrainStore, Depends(_terrains)]
FlightStoreDep = Annotated[FlightPlanStore, Depends(_flights)]
JobsDep = Annotated[JobBoard, Depends(_jobs)]
PoolDep = Annotated[SolverPool, Depends(_pool)]
MetricsDep = Annotated[Metrics, Depends(_metrics)]
InFlightDep = Annotated[SolvesInFlight, Depends(_in_flight)]

_api_key_header = APIKeyHeader(
    name="X-API-Key", auto_error=False, description="One of FIREDROP_API_KEYS"
)
_bearer = HTTPBearer(auto_error=False, description="One of FIREDROP_API_KEYS, as a bearer token")


def check_api_key(settings: Settings, headers: Mapping[str, str]) -> None:
    """Let a write or an export through only with a configured key (when keys are
    configured at all). Exports are as costly as a write (megabytes of text computed
    on request), so they are held to the same key.

    Runs before the body is read (``server.api.json_body``), so a client
    without a key cannot make the service parse anything.
    """
    keys = settings.key_values()
    if not keys:
        return
    scheme, _, credentials = headers.get("authorization", "").partition(" ")
    bearer = credentials.strip() if scheme.lower() == "bearer" else ""
    given = headers.get("x-api-key") or bearer
    challenge = {"WWW-Authenticate": 'Bearer realm="firedrop"'}
    if not given:
        raise ServiceError(
            401,
            "this service needs an API key for writes and exports: send it in the X-API-Key "
            "header "
            "or as Authorization: Bearer <key>",
            slug="api-key-required",
            headers=challenge,
        )
    # Compare against every key in constant time, so timing tells nothing about them.
    matches = [hmac.compare_digest(given.encode(), key.encode()) for key in keys]
    if not any(matches):
        raise ServiceError(
            401,
            "the API key is not one this service accepts; check FIREDROP_API_KEYS on the server",
            title="API key rejected",
            slug="api-key-rejected",
            headers=challenge,
        )


def require_key(
    request: Request,
    settings: SettingsDep,
    api_key: Annotated[str | None, Security(_api_key_header)],
    bearer: Annotated[HTTPAuthorizationCredentials | None, Security(_bearer)],
) -> None:
    """The key check as a dependency: it puts the schemes in the OpenAPI document."""
    check_api_key(settings, request.headers)


KeyRequired = Depends(require_key)
"""The key check of writes (plans, re-plans, deletes) and exports."""
