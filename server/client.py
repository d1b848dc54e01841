"""Typed HTTP clients of the firedrop service: ``FiredropClient`` and ``AsyncFiredropClient``.

Both speak the models of ``schemas`` and raise ``PlanningError`` for every
answer that is not a success, with the service's RFC 9457 problem attached.
They share one description of each call (``_Call``), so the sync and async
clients cannot drift apart.

Example::

    from schemas import PlanRequest, Payload
    from server.client import FiredropClient

    with FiredropClient("http://127.0.0.1:8000", api_key="...") as client:
        plan = client.plan(PlanRequest(payload=Payload(mass_kg=0.85)))
        csv_text = client.trajectory(plan.id, format="csv")
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import AsyncIterator, Iterator
from dataclasses import dataclass, field
from datetime import datetime
from typing import Any, Literal

import httpx
from pydantic import BaseModel, ValidationError

from schemas import (
    EnvelopeRequest,
    EnvelopeResponse,
    Health,
    Plan,
    PlanJob,
    PlanPage,
    PlanRequest,
    PlanStatus,
    PlanSummary,
    Problem,
    Readiness,
    ReplanRequest,
)

__all__ = [
    "AsyncFiredropClient",
    "FiredropClient",
    "PlanPending",
    "PlanningError",
    "TrajectoryFormat",
]

TrajectoryFormat = Literal["json", "csv", "mrs", "px4", "qgc"]

_POLL_FLOOR_S = 0.05
_POLL_CEILING_S = 2.0


class PlanningError(Exception):
    """The service (or the way to it) refused or failed a call.

    ``status`` is the HTTP status, or 0 when no answer came (connection
    refused, timeout). ``problem`` is the RFC 9457 problem the service sent,
    or one made up from what came back.
    """

    def __init__(self, status: int, problem: Problem):
        self.status = status
        self.problem = problem
        super().__init__(self._text())

    def _text(self) -> str:
        head = f"{self.problem.title} (HTTP {self.status})" if self.status else self.problem.title
        lines = [f"{head}: {self.problem.detail}" if self.problem.detail else head]
        for err in self.problem.errors:
            lines.append(f"  {err.loc}: {err.message}")
        return "\n".join(lines)


class PlanPending(PlanningError):
    """The plan is still being computed; ``job`` says where it is."""

    def __init__(self, job: PlanJob):
        self.job = job
        super().__init__(
            202,
            Problem(
                title="Plan not ready",
                status=202,
                detail=f"plan {job.id} is {job.state}; poll {job.location}",
            ),
        )


@dataclass
class _Call:
    """One HTTP call, described once for both clients."""

    method: str
    path: str
    params: dict[str, Any] = field(default_factory=dict)
    body: Any = None
    ok: tuple[int, ...] = (200,)


def _dump(model: BaseModel | dict) -> Any:
    if isinstance(model, BaseModel):
        return model.model_dump(mode="json", exclude_unset=False)
    return model


def _problem_from(response: httpx.Response) -> PlanningError:
    """Turn a non-success answer into a PlanningError, problem+json or not."""
    try:
        problem = Problem.model_validate(response.json())
    except (ValueError, ValidationError):
        text = response.text.strip().replace("\n", " ")
        problem = Problem(
            title=response.reason_phrase or "HTTP error",
            status=response.status_code,
            detail=text[:300] or f"the service answered {response.status_code} with no body",
        )
    return PlanningError(response.status_code, problem)


def _unreachable(base_url: str, exc: httpx.HTTPError) -> PlanningError:
    kind = "timed out" if isinstance(exc, httpx.TimeoutException) else "failed"
    return PlanningError(
        0,
        Problem(
            title="Cannot reach the firedrop service",
            status=0,
            detail=f"the request to {base_url} {kind}: {str(exc) or type(exc).__name__}; "
            "check the URL and that the service runs",
        ),
    )


def _retry_after(response: httpx.Response, default: float) -> float:
    try:
        value = float(response.headers.get("Retry-After", default))
    except ValueError:
        value = default
    return min(max(value, _POLL_FLOOR_S), _POLL_CEILING_S)


def _list_params(
    limit: int,
    cursor: str | None,
    since: datetime | None,
    until: datetime | None,
    status: PlanStatus | None,
) -> dict[str, Any]:
    params: dict[str, Any] = {"limit": limit}
    if cursor:
        params["cursor"] = cursor
    if since:
        params["since"] = since.isoformat()
    if until:
        params["until"] = until.isoformat()
    if status:
        params["status"] = status
    return params


def _headers(api_key: str | None) -> dict[str, str]:
    headers = {"Accept": "application/json, application/problem+json"}
    if api_key:
        headers["X-API-Key"] = api_key
    return headers


class FiredropClient:
    """Synchronous client. Use as a context manager, or call ``close()``.

    Parameters
    ----------
    base_url
        The service root, e.g. ``http://127.0.0.1:8000`` (no ``/v1``).
    api_key
        Sent as ``X-API-Key``; needed for writes when the service has keys.
    timeout
        Seconds for any one HTTP exchange. ``plan`` waits longer in total:
        it polls until the plan is ready or ``timeout`` has passed again.
    """

    def __init__(
        self,
        base_url: str,
        api_key: str | None = None,
        timeout: float = 30.0,
        *,
        transport: httpx.BaseTransport | None = None,
    ):
        self.base_url = base_url.rstrip("/")
        self.timeout = timeout
        self._http = httpx.Client(
            base_url=self.base_url,
            headers=_headers(api_key),
            timeout=timeout,
            transport=transport,
        )

    def __enter__(self) -> FiredropClient:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def close(self) -> None:
        self._http.close()

    def _send(self, call: _Call) -> httpx.Response:
        try:
            response = self._http.request(
                call.method, call.path, params=call.params or None, json=call.body
            )
        except httpx.HTTPError as exc:
            raise _unreachable(self.base_url, exc) from None
        if response.status_code not in call.ok:
            raise _problem_from(response)
        return response

    # Plans.

    def submit(self, request: PlanRequest | dict, deadline_s: float = 5.0) -> str:
        """Queue a plan (``wait=false``) and return its id at once."""
        response = self._send(
            _Call(
                "POST",
                "/v1/plans",
                {"wait": "false", "deadline_s": deadline_s},
                _dump(request),
                ok=(201, 202),
            )
        )
        return response.json()["id"]

    def plan(self, request: PlanRequest | dict, deadline_s: float = 5.0) -> Plan:
        """Plan a drop and wait for it. Infeasible plans are returned, not raised."""
        response = self._send(
            _Call("POST", "/v1/plans", {"deadline_s": deadline_s}, _dump(request), ok=(201, 202))
        )
        return self._finish(response)

    def replan(self, plan_id: str, request: ReplanRequest | dict, deadline_s: float = 5.0) -> Plan:
        """Re-plan from the vehicle's current state along a stored plan (warm start)."""
        response = self._send(
            _Call(
                "POST",
                f"/v1/plans/{plan_id}/replan",
                {"deadline_s": deadline_s},
                _dump(request),
                ok=(201, 202),
            )
        )
        return self._finish(response)

    def _finish(self, response: httpx.Response) -> Plan:
        if response.status_code != 202:
            return Plan.model_validate(response.json())
        job = PlanJob.model_validate(response.json())
        return self.get_plan(job.id, wait_s=self.timeout)

    def poll(self, plan_id: str) -> Plan | PlanJob:
        """One look: the plan if it is ready, else its job (queued or running)."""
        response = self._send(_Call("GET", f"/v1/plans/{plan_id}", ok=(200, 202)))
        if response.status_code == 202:
            return PlanJob.model_validate(response.json())
        return Plan.model_validate(response.json())

    def get_plan(self, plan_id: str, wait_s: float = 0.0) -> Plan:
        """The stored plan; waits up to ``wait_s`` for one still being computed.

        Raises ``PlanPending`` if it is still not ready, ``PlanningError``
        (404) if there is no such plan, or the job's problem if it failed.
        """
        give_up = time.monotonic() + wait_s
        while True:
            response = self._send(_Call("GET", f"/v1/plans/{plan_id}", ok=(200, 202)))
            if response.status_code == 200:
                return Plan.model_validate(response.json())
            job = PlanJob.model_validate(response.json())
            pause = _retry_after(response, 0.2)
            if time.monotonic() + pause > give_up:
                raise PlanPending(job)
            time.sleep(pause)

    def list_plans(
        self,
        limit: int = 50,
        cursor: str | None = None,
        since: datetime | None = None,
        until: datetime | None = None,
        status: PlanStatus | None = None,
    ) -> PlanPage:
        """One page of plans, newest first; pass ``page.next_cursor`` for the next."""
        params = _list_params(limit, cursor, since, until, status)
        return PlanPage.model_validate(self._send(_Call("GET", "/v1/plans", params)).json())

    def iter_plans(self, **filters: Any) -> Iterator[PlanSummary]:
        """Every plan matching the filters of ``list_plans``, page after page."""
        cursor = None
        while True:
            page = self.list_plans(cursor=cursor, **filters)
            yield from page.items
            if not page.next_cursor:
                return
            cursor = page.next_cursor

    def delete_plan(self, plan_id: str) -> None:
        self._send(_Call("DELETE", f"/v1/plans/{plan_id}", ok=(204,)))

    def trajectory(self, plan_id: str, format: TrajectoryFormat = "json", dt: float = 0.02) -> str:
        """The plan's trajectory as export text (JSON, CSV, MRS, PX4 or a QGC ``.plan``)."""
        params = {"format": format, "dt": dt}
        return self._send(_Call("GET", f"/v1/plans/{plan_id}/trajectory", params)).text

    # Figures and health.

    def envelope(self, request: EnvelopeRequest | dict) -> EnvelopeResponse:
        response = self._send(_Call("POST", "/v1/envelope", body=_dump(request)))
        return EnvelopeResponse.model_validate(response.json())

    def healthz(self) -> Health:
        return Health.model_validate(self._send(_Call("GET", "/healthz")).json())

    def readyz(self) -> Readiness:
        """Readiness, also when not ready (503): then ``ready`` is False and ``detail`` says why."""
        response = self._send(_Call("GET", "/readyz", ok=(200, 503)))
        return _readiness(response)

    def wait_ready(self, timeout_s: float = 60.0) -> Readiness:
        """Block until the workers have built their solvers, or raise after ``timeout_s``."""
        give_up = time.monotonic() + timeout_s
        while True:
            try:
                readiness = self.readyz()
                if readiness.ready:
                    return readiness
                why = readiness.detail
            except PlanningError as exc:
                why = str(exc)
            if time.monotonic() > give_up:
                raise PlanningError(
                    503,
                    Problem(
                        title="Service not ready",
                        status=503,
                        detail=f"not ready after {timeout_s:g} s: {why}",
                    ),
                )
            time.sleep(0.2)


def _readiness(response: httpx.Response) -> Readiness:
    body = response.json()
    if response.status_code == 200:
        return Readiness.model_validate(body)
    # A 503 is a problem+json; the readiness figures ride along as an extension member.
    if isinstance(body.get("readiness"), dict):
        return Readiness.model_validate(body["readiness"])
    raise _problem_from(response)


class AsyncFiredropClient:
    """The same calls as ``FiredropClient``, for asyncio code. Use ``async with``."""

    def __init__(
        self,
        base_url: str,
        api_key: str | None = None,
        timeout: float = 30.0,
        *,
        transport: httpx.AsyncBaseTransport | None = None,
    ):
        self.base_url = base_url.rstrip("/")
        self.timeout = timeout
        self._http = httpx.AsyncClient(
            base_url=self.base_url,
            headers=_headers(api_key),
            timeout=timeout,
            transport=transport,
        )

    async def __aenter__(self) -> AsyncFiredropClient:
        return self

    async def __aexit__(self, *exc_info: object) -> None:
        await self.aclose()

    async def aclose(self) -> None:
        await self._http.aclose()

    async def _send(self, call: _Call) -> httpx.Response:
        try:
            response = await self._http.request(
                call.method, call.path, params=call.params or None, json=call.body
            )
        except httpx.HTTPError as exc:
            raise _unreachable(self.base_url, exc) from None
        if response.status_code not in call.ok:
            raise _problem_from(response)
        return response

    async def submit(self, request: PlanRequest | dict, deadline_s: float = 5.0) -> str:
        response = await self._send(
            _Call(
                "POST",
                "/v1/plans",
                {"wait": "false", "deadline_s": deadline_s},
                _dump(request),
                ok=(201, 202),
            )
        )
        return response.json()["id"]

    async def plan(self, request: PlanRequest | dict, deadline_s: float = 5.0) -> Plan:
        response = await self._send(
            _Call("POST", "/v1/plans", {"deadline_s": deadline_s}, _dump(request), ok=(201, 202))
        )
        return await self._finish(response)

    async def replan(
        self, plan_id: str, request: ReplanRequest | dict, deadline_s: float = 5.0
    ) -> Plan:
        response = await self._send(
            _Call(
                "POST",
                f"/v1/plans/{plan_id}/replan",
                {"deadline_s": deadline_s},
                _dump(request),
                ok=(201, 202),
            )
        )
        return await self._finish(response)

    async def _finish(self, response: httpx.Response) -> Plan:
        if response.status_code != 202:
            return Plan.model_validate(response.json())
        job = PlanJob.model_validate(response.json())
        return await self.get_plan(job.id, wait_s=self.timeout)

    async def poll(self, plan_id: str) -> Plan | PlanJob:
        response = await self._send(_Call("GET", f"/v1/plans/{plan_id}", ok=(200, 202)))
        if response.status_code == 202:
            return PlanJob.model_validate(response.json())
        return Plan.model_validate(response.json())

    async def get_plan(self, plan_id: str, wait_s: float = 0.0) -> Plan:
        give_up = time.monotonic() + wait_s
        while True:
            response = await self._send(_Call("GET", f"/v1/plans/{plan_id}", ok=(200, 202)))
            if response.status_code == 200:
                return Plan.model_validate(response.json())
            job = PlanJob.model_validate(response.json())
            pause = _retry_after(response, 0.2)
            if time.monotonic() + pause > give_up:
                raise PlanPending(job)
            await asyncio.sleep(pause)

    async def list_plans(
        self,
        limit: int = 50,
        cursor: str | None = None,
        since: datetime | None = None,
        until: datetime | None = None,
        status: PlanStatus | None = None,
    ) -> PlanPage:
        params = _list_params(limit, cursor, since, until, status)
        response = await self._send(_Call("GET", "/v1/plans", params))
        return PlanPage.model_validate(response.json())

    async def iter_plans(self, **filters: Any) -> AsyncIterator[PlanSummary]:
        cursor = None
        while True:
            page = await self.list_plans(cursor=cursor, **filters)
            for item in page.items:
                yield item
            if not page.next_cursor:
                return
            cursor = page.next_cursor

    async def delete_plan(self, plan_id: str) -> None:
        await self._send(_Call("DELETE", f"/v1/plans/{plan_id}", ok=(204,)))

    async def trajectory(
        self, plan_id: str, format: TrajectoryFormat = "json", dt: float = 0.02
    ) -> str:
        params = {"format": format, "dt": dt}
        response = await self._send(_Call("GET", f"/v1/plans/{plan_id}/trajectory", params))
        return response.text

    async def envelope(self, request: EnvelopeRequest | dict) -> EnvelopeResponse:
        response = await self._send(_Call("POST", "/v1/envelope", body=_dump(request)))
        return EnvelopeResponse.model_validate(response.json())

    async def healthz(self) -> Health:
        return Health.model_validate((await self._send(_Call("GET", "/healthz"))).json())

    async def readyz(self) -> Readiness:
        return _readiness(await self._send(_Call("GET", "/readyz", ok=(200, 503))))

    async def wait_ready(self, timeout_s: float = 60.0) -> Readiness:
        give_up = time.monotonic() + timeout_s
        while True:
            try:
                readiness = await self.readyz()
                if readiness.ready:
                    return readiness
                why = readiness.detail
            except PlanningError as exc:
                why = str(exc)
            if time.monotonic() > give_up:
                raise PlanningError(
                    503,
                    Problem(
                        title="Service not ready",
                        status=503,
                        detail=f"not ready after {timeout_s:g} s: {why}",
                    ),
                )
            await asyncio.sleep(0.2)
