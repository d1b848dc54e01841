"""Typed HTTP clients of the firedrop service: ``FiredropClient`` and ``AsyncFiredropClient``.

Both speak the models of ``schemas`` and raise ``PlanningError`` for every
answer that is not a success, with the service's RFC 9457 problem attached.

Each call is described once, as a *flow*: a generator that yields the HTTP
exchanges (``_Request``) and pauses (``_Pause``) it needs, is sent what came
back, and returns the answer. It does no I/O itself (the "sans-io" pattern).
``FiredropClient`` carries a flow out with ``httpx.Client`` and
``time.sleep``, ``AsyncFiredropClient`` with ``httpx.AsyncClient`` and
``asyncio.sleep``; the ``_endpoint`` decorator makes each flow a method of
both, so the two clients cannot drift apart.

Example::

    from schemas import PlanRequest, Payload
    from firedrop.client import FiredropClient

    with FiredropClient("http://127.0.0.1:8000", api_key="...") as client:
        plan = client.plan(PlanRequest(payload=Payload(mass_kg=0.85)))
        csv_text = client.trajectory(plan.id, format="csv")
"""

from __future__ import annotations

import asyncio
import inspect
import time
from collections.abc import AsyncIterator, Callable, Coroutine, Generator, Iterator
from dataclasses import dataclass, field
from datetime import datetime
from typing import Any, Concatenate, Generic, Literal, ParamSpec, TypeAlias, TypeVar, overload

import httpx
from pydantic import BaseModel, ValidationError

from schemas import (
    EnvelopeRequest,
    EnvelopeResponse,
    Flight,
    FlightPage,
    FlightReport,
    FlightSummary,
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
    Sortie,
    SortieJob,
    SortieRequest,
    TerrainInfo,
)

__all__ = [
    "AsyncFiredropClient",
    "FiredropClient",
    "PlanPending",
    "PlanningError",
    "TrajectoryFormat",
]

TrajectoryFormat = Literal[
    "json",
    "csv",
    "mrs",
    "px4",
    "qgc",
    "px4_setpoints",
    "ardupilot_guided",
    "px4_params",
    "ardupilot_params",
    "mrs_meta",
    "ardupilot_waypoints",
]

_POLL_FLOOR_S = 0.05
_POLL_CEILING_S = 2.0

T = TypeVar("T")
P = ParamSpec("P")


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
        """The title, the detail, then each field's refusal the detail does not already say
        (a scenario's problem puts its one field's words in the detail too: said once)."""
        head = f"{self.problem.title} (HTTP {self.status})" if self.status else self.problem.title
        detail = self.problem.detail or ""
        lines = [f"{head}: {detail}" if detail else head]
        for err in self.problem.errors:
            line = f"{err.loc}: {err.message}"
            if line not in detail:
                lines.append(f"  {line}")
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


# The steps a flow yields, and what a client sends back for each.


@dataclass(frozen=True)
class _Request:
    """One HTTP exchange; any status outside ``ok`` is an error."""

    method: str
    path: str
    params: dict[str, Any] = field(default_factory=dict)
    body: Any = None
    ok: tuple[int, ...] = (200,)
    content: bytes | None = None
    """A raw body (a GeoTIFF) sent as ``content_type`` instead of ``body``'s JSON."""
    content_type: str | None = None


@dataclass(frozen=True)
class _Pause:
    """Wait ``seconds`` before the next step (polling)."""

    seconds: float


_Step: TypeAlias = _Request | _Pause
_Answer: TypeAlias = httpx.Response | PlanningError | None
"""What a client sends into a flow: the response to a ``_Request`` (or the
``PlanningError`` of no response), ``None`` after a ``_Pause`` or an item."""

Flow: TypeAlias = Generator[_Step, Any, T]
"""A call of the service: yields steps, returns the answer of type ``T``."""
Stream: TypeAlias = Generator[_Step | T, Any, None]
"""A paged call: yields steps and, between them, the items of type ``T``."""


def _exchange(request: _Request) -> Flow[httpx.Response]:
    """Yield ``request``; return its response, or raise what the service refused."""
    answer: httpx.Response | PlanningError = yield request
    if isinstance(answer, PlanningError):
        raise answer
    if answer.status_code not in request.ok:
        raise _problem_from(answer)
    return answer


def _send_options(step: _Request) -> dict[str, Any]:
    """httpx's arguments for a request's query and body: JSON, or raw bytes with their type."""
    options: dict[str, Any] = {"params": step.params or None}
    if step.content is None:
        options["json"] = step.body
    else:
        options["content"] = step.content
        options["headers"] = {"Content-Type": step.content_type or "application/octet-stream"}
    return options


def _pause(seconds: float) -> Flow[None]:
    yield _Pause(seconds)


def _dump(model: BaseModel | dict[str, Any]) -> Any:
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


def _readiness(response: httpx.Response) -> Readiness:
    body = response.json()
    if response.status_code == 200:
        return Readiness.model_validate(body)
    # A 503 is a problem+json; the readiness figures ride along as an extension member.
    if isinstance(body.get("readiness"), dict):
        return Readiness.model_validate(body["readiness"])
    raise _problem_from(response)


def _not_ready(timeout_s: float, why: str) -> PlanningError:
    return PlanningError(
        503,
        Problem(
            title="Service not ready",
            status=503,
            detail=f"not ready after {timeout_s:g} s: {why}",
        ),
    )


# From a flow to a method of each client.


def _method_signature(flow: Callable[..., Any]) -> inspect.Signature:
    """The flow's signature as a client method shows it: no ``self``, no return type."""
    signature = inspect.signature(flow)
    return signature.replace(
        parameters=list(signature.parameters.values())[1:],
        return_annotation=inspect.Signature.empty,
    )


def _dress(method: Callable[..., Any], flow: Callable[..., Any]) -> None:
    """Give a client's method the name, docstring and signature of its flow."""
    method.__name__ = flow.__name__
    method.__qualname__ = flow.__qualname__
    method.__doc__ = flow.__doc__
    method.__signature__ = _method_signature(flow)  # type: ignore[attr-defined]


class _Endpoint(Generic[P, T]):
    """A call described once by ``flow``: a method of both clients.

    On a client it is the method that carries the flow out (returning ``T``,
    or a coroutine of ``T`` on the async client); on the class it is the flow
    itself, so one flow can build on another with ``yield from``.
    """

    def __init__(self, flow: Callable[Concatenate[_ServiceCalls, P], Flow[T]]) -> None:
        self.flow = flow
        self.__doc__ = flow.__doc__

    @overload
    def __get__(
        self, client: None, owner: type | None = None
    ) -> Callable[Concatenate[_ServiceCalls, P], Flow[T]]: ...
    @overload
    def __get__(self, client: FiredropClient, owner: type | None = None) -> Callable[P, T]: ...
    @overload
    def __get__(
        self, client: AsyncFiredropClient, owner: type | None = None
    ) -> Callable[P, Coroutine[Any, Any, T]]: ...
    def __get__(self, client: _ServiceCalls | None, owner: type | None = None) -> Any:
        if client is None:
            return self.flow
        method = client._bind(self.flow)
        _dress(method, self.flow)
        return method


class _PagedEndpoint(Generic[P, T]):
    """A paged call described once by ``stream``: an iterator method of both clients."""

    def __init__(self, stream: Callable[Concatenate[_ServiceCalls, P], Stream[T]]) -> None:
        self.stream = stream
        self.__doc__ = stream.__doc__

    @overload
    def __get__(
        self, client: None, owner: type | None = None
    ) -> Callable[Concatenate[_ServiceCalls, P], Stream[T]]: ...
    @overload
    def __get__(
        self, client: FiredropClient, owner: type | None = None
    ) -> Callable[P, Iterator[T]]: ...
    @overload
    def __get__(
        self, client: AsyncFiredropClient, owner: type | None = None
    ) -> Callable[P, AsyncIterator[T]]: ...
    def __get__(self, client: _ServiceCalls | None, owner: type | None = None) -> Any:
        if client is None:
            return self.stream
        method = client._bind_stream(self.stream)
        _dress(method, self.stream)
        return method


# The calls, once.


class _ServiceCalls:
    """Every call of the service as a flow; the clients add the I/O."""

    base_url: str
    timeout: float

    def _bind(self, flow: Callable[Concatenate[_ServiceCalls, P], Flow[T]]) -> Callable[P, Any]:
        raise NotImplementedError

    def _bind_stream(
        self, stream: Callable[Concatenate[_ServiceCalls, P], Stream[T]]
    ) -> Callable[P, Any]:
        raise NotImplementedError

    # Plans.

    @_Endpoint
    def submit(self, request: PlanRequest | dict[str, Any], deadline_s: float = 5.0) -> Flow[str]:
        """Queue a plan (``wait=false``) and return its id at once."""
        params = {"wait": "false", "deadline_s": deadline_s}
        response = yield from _exchange(
            _Request("POST", "/v1/plans", params, _dump(request), ok=(201, 202))
        )
        plan_id: str = response.json()["id"]
        return plan_id

    @_Endpoint
    def plan(
        self, request: PlanRequest | dict[str, Any], deadline_s: float = 5.0, reuse: bool = True
    ) -> Flow[Plan]:
        """Plan a drop and wait for it. Infeasible plans are returned, not raised.

        ``reuse=False`` solves afresh where the service would answer an identical
        earlier request from its store (docs/service.md, "Identical requests")."""
        params: dict[str, Any] = {"deadline_s": deadline_s}
        if not reuse:
            params["reuse"] = "false"
        response = yield from _exchange(
            _Request("POST", "/v1/plans", params, _dump(request), ok=(201, 202))
        )
        return (yield from self._finish(response))

    @_Endpoint
    def replan(
        self, plan_id: str, request: ReplanRequest | dict[str, Any], deadline_s: float = 5.0
    ) -> Flow[Plan]:
        """Re-plan from the vehicle's current state along a stored plan (warm start)."""
        path, params = f"/v1/plans/{plan_id}/replan", {"deadline_s": deadline_s}
        response = yield from _exchange(
            _Request("POST", path, params, _dump(request), ok=(201, 202))
        )
        return (yield from self._finish(response))

    def _finish(self, response: httpx.Response) -> Flow[Plan]:
        """The plan of a POST: in the answer, or polled for when the service said 202."""
        if response.status_code != 202:
            return Plan.model_validate(response.json())
        job = PlanJob.model_validate(response.json())
        return (yield from _ServiceCalls.get_plan(self, job.id, wait_s=self.timeout))

    @_Endpoint
    def poll(self, plan_id: str) -> Flow[Plan | PlanJob]:
        """One look: the plan if it is ready, else its job (queued or running)."""
        response = yield from _exchange(_Request("GET", f"/v1/plans/{plan_id}", ok=(200, 202)))
        if response.status_code == 202:
            return PlanJob.model_validate(response.json())
        return Plan.model_validate(response.json())

    @_Endpoint
    def get_plan(self, plan_id: str, wait_s: float = 0.0) -> Flow[Plan]:
        """The stored plan; waits up to ``wait_s`` for one still being computed.

        Raises ``PlanPending`` if it is still not ready, ``PlanningError``
        (404) if there is no such plan, or the job's problem if it failed.
        """
        give_up = time.monotonic() + wait_s
        while True:
            response = yield from _exchange(_Request("GET", f"/v1/plans/{plan_id}", ok=(200, 202)))
            if response.status_code == 200:
                return Plan.model_validate(response.json())
            job = PlanJob.model_validate(response.json())
            pause = _retry_after(response, 0.2)
            if time.monotonic() + pause > give_up:
                raise PlanPending(job)
            yield from _pause(pause)

    @_Endpoint
    def list_plans(
        self,
        limit: int = 50,
        cursor: str | None = None,
        since: datetime | None = None,
        until: datetime | None = None,
        status: PlanStatus | None = None,
    ) -> Flow[PlanPage]:
        """One page of plans, newest first; pass ``page.next_cursor`` for the next."""
        params = _list_params(limit, cursor, since, until, status)
        response = yield from _exchange(_Request("GET", "/v1/plans", params))
        return PlanPage.model_validate(response.json())

    @_PagedEndpoint
    def iter_plans(self, **filters: Any) -> Stream[PlanSummary]:
        """Every plan matching the filters of ``list_plans``, page after page."""
        cursor = None
        while True:
            page = yield from _ServiceCalls.list_plans(self, cursor=cursor, **filters)
            # The clients send None back for an item, which a list's iterator takes.
            yield from page.items
            if not page.next_cursor:
                return
            cursor = page.next_cursor

    @_Endpoint
    def delete_plan(self, plan_id: str) -> Flow[None]:
        """Delete a stored plan, or cancel one still queued."""
        yield from _exchange(_Request("DELETE", f"/v1/plans/{plan_id}", ok=(204,)))

    @_Endpoint
    def trajectory(
        self,
        plan_id: str,
        format: TrajectoryFormat = "json",
        dt: float | None = None,
        vehicle: str | None = None,
    ) -> Flow[str]:
        """The plan's trajectory as export text (see docs/service.md, Exports and Flight stacks).

        ``dt`` None takes the service's default for the format (0.2 s for
        ``mrs``/``mrs_meta``, the MRS loader's; 0.02 s otherwise); ``vehicle``
        is the MAV_TYPE name of a ``qgc`` mission (default hexarotor).
        """
        params: dict[str, Any] = {"format": format}
        if dt is not None:
            params["dt"] = dt
        if vehicle is not None:
            params["vehicle"] = vehicle
        response = yield from _exchange(_Request("GET", f"/v1/plans/{plan_id}/trajectory", params))
        return response.text

    # Flights.

    @_Endpoint
    def post_flight(
        self, plan_id: str, report: FlightReport | dict[str, Any]
    ) -> Flow[FlightSummary]:
        """Store a flight's report with its plan (``firedrop fly --post``); its id and figures."""
        path = f"/v1/plans/{plan_id}/flights"
        response = yield from _exchange(_Request("POST", path, body=_dump(report), ok=(201,)))
        return FlightSummary.model_validate(response.json())

    @_Endpoint
    def list_flights(
        self, plan_id: str, limit: int = 20, cursor: str | None = None
    ) -> Flow[FlightPage]:
        """One page of the plan's flights, newest first; pass ``page.next_cursor`` for the next."""
        params: dict[str, Any] = {"limit": limit}
        if cursor:
            params["cursor"] = cursor
        response = yield from _exchange(_Request("GET", f"/v1/plans/{plan_id}/flights", params))
        return FlightPage.model_validate(response.json())

    @_Endpoint
    def get_flight(self, plan_id: str, flight_id: str) -> Flow[Flight]:
        """One flight of the plan, with its report and flown track."""
        path = f"/v1/plans/{plan_id}/flights/{flight_id}"
        response = yield from _exchange(_Request("GET", path))
        return Flight.model_validate(response.json())

    # Sorties.

    @_Endpoint
    def submit_sortie(
        self, request: SortieRequest | dict[str, Any], deadline_s: float | None = None
    ) -> Flow[SortieJob]:
        """Queue a sortie (``POST /v1/sorties``); poll the job's ``location`` with
        :meth:`poll_sortie`. ``deadline_s``: each drop's plan's, None the service's default."""
        params = {} if deadline_s is None else {"deadline_s": deadline_s}
        response = yield from _exchange(
            _Request("POST", "/v1/sorties", params, _dump(request), ok=(202,))
        )
        return SortieJob.model_validate(response.json())

    @_Endpoint
    def poll_sortie(self, sortie_id: str) -> Flow[Sortie | SortieJob]:
        """One look: the sortie if it is planned (200), else its job with ``drops_done``."""
        response = yield from _exchange(_Request("GET", f"/v1/sorties/{sortie_id}", ok=(200, 202)))
        if response.status_code == 202:
            return SortieJob.model_validate(response.json())
        return Sortie.model_validate(response.json())

    # Figures and health.

    @_Endpoint
    def envelope(self, request: EnvelopeRequest | dict[str, Any]) -> Flow[EnvelopeResponse]:
        """The flight envelope (eqs. 3-5) of a vehicle, loaded and empty."""
        response = yield from _exchange(_Request("POST", "/v1/envelope", body=_dump(request)))
        return EnvelopeResponse.model_validate(response.json())

    @_Endpoint
    def upload_terrain(
        self, tiff: bytes, vertical_datum: str | None = None, name: str | None = None
    ) -> Flow[TerrainInfo]:
        """Store a GeoTIFF DEM (``POST /v1/terrains``); its ``id`` is a plan's
        ``environment.terrain.dem_id``. ``vertical_datum`` when the file does not say."""
        params = {
            k: v for k, v in (("vertical_datum", vertical_datum), ("name", name)) if v is not None
        }
        response = yield from _exchange(
            _Request(
                "POST", "/v1/terrains", params, ok=(201,), content=tiff, content_type="image/tiff"
            )
        )
        return TerrainInfo.model_validate(response.json())

    @_Endpoint
    def terrain(self, terrain_id: str) -> Flow[TerrainInfo]:
        """A stored DEM's metadata (``GET /v1/terrains/{id}``)."""
        response = yield from _exchange(_Request("GET", f"/v1/terrains/{terrain_id}"))
        return TerrainInfo.model_validate(response.json())

    @_Endpoint
    def terrain_file(self, terrain_id: str) -> Flow[bytes]:
        """A stored DEM's GeoTIFF as it was uploaded (``GET /v1/terrains/{id}?format=tiff``)."""
        response = yield from _exchange(
            _Request("GET", f"/v1/terrains/{terrain_id}", {"format": "tiff"})
        )
        return response.content

    @_Endpoint
    def healthz(self) -> Flow[Health]:
        """Liveness: the service answers."""
        response = yield from _exchange(_Request("GET", "/healthz"))
        return Health.model_validate(response.json())

    @_Endpoint
    def readyz(self) -> Flow[Readiness]:
        """Readiness, also when not ready (503): then ``ready`` is False and ``detail`` says why."""
        response = yield from _exchange(_Request("GET", "/readyz", ok=(200, 503)))
        return _readiness(response)

    @_Endpoint
    def wait_ready(self, timeout_s: float = 60.0) -> Flow[Readiness]:
        """Block until the workers have built their solvers, or raise after ``timeout_s``."""
        give_up = time.monotonic() + timeout_s
        while True:
            try:
                readiness = yield from _ServiceCalls.readyz(self)
                if readiness.ready:
                    return readiness
                why = readiness.detail
            except PlanningError as exc:
                why = str(exc)
            if time.monotonic() > give_up:
                raise _not_ready(timeout_s, why)
            yield from _pause(0.2)


# The two clients: the same flows, carried out with blocking or asyncio I/O.


class FiredropClient(_ServiceCalls):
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

    def _bind(self, flow: Callable[Concatenate[_ServiceCalls, P], Flow[T]]) -> Callable[P, T]:
        def method(*args: P.args, **kwargs: P.kwargs) -> T:
            return self._run(flow(self, *args, **kwargs))

        return method

    def _bind_stream(
        self, stream: Callable[Concatenate[_ServiceCalls, P], Stream[T]]
    ) -> Callable[P, Iterator[T]]:
        def method(*args: P.args, **kwargs: P.kwargs) -> Iterator[T]:
            return self._iterate(stream(self, *args, **kwargs))

        return method

    def _run(self, flow: Flow[T]) -> T:
        answer: _Answer = None
        while True:
            try:
                step = flow.send(answer)
            except StopIteration as done:
                result: T = done.value
                return result
            answer = self._carry_out(step)

    def _iterate(self, stream: Stream[T]) -> Iterator[T]:
        answer: _Answer = None
        while True:
            try:
                step = stream.send(answer)
            except StopIteration:
                return
            if isinstance(step, _Request | _Pause):
                answer = self._carry_out(step)
            else:
                answer = None
                yield step

    def _carry_out(self, step: _Step) -> _Answer:
        if isinstance(step, _Pause):
            time.sleep(step.seconds)
            return None
        try:
            return self._http.request(step.method, step.path, **_send_options(step))
        except httpx.HTTPError as exc:
            return _unreachable(self.base_url, exc)


class AsyncFiredropClient(_ServiceCalls):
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

    def _bind(
        self, flow: Callable[Concatenate[_ServiceCalls, P], Flow[T]]
    ) -> Callable[P, Coroutine[Any, Any, T]]:
        async def method(*args: P.args, **kwargs: P.kwargs) -> T:
            return await self._run(flow(self, *args, **kwargs))

        return method

    def _bind_stream(
        self, stream: Callable[Concatenate[_ServiceCalls, P], Stream[T]]
    ) -> Callable[P, AsyncIterator[T]]:
        def method(*args: P.args, **kwargs: P.kwargs) -> AsyncIterator[T]:
            return self._iterate(stream(self, *args, **kwargs))

        return method

    async def _run(self, flow: Flow[T]) -> T:
        answer: _Answer = None
        while True:
            try:
                step = flow.send(answer)
            except StopIteration as done:
                result: T = done.value
                return result
            answer = await self._carry_out(step)

    async def _iterate(self, stream: Stream[T]) -> AsyncIterator[T]:
        answer: _Answer = None
        while True:
            try:
                step = stream.send(answer)
            except StopIteration:
                return
            if isinstance(step, _Request | _Pause):
                answer = await self._carry_out(step)
            else:
                answer = None
                yield step

    async def _carry_out(self, step: _Step) -> _Answer:
        if isinstance(step, _Pause):
            await asyncio.sleep(step.seconds)
            return None
        try:
            return await self._http.request(step.method, step.path, **_send_options(step))
        except httpx.HTTPError as exc:
            return _unreachable(self.base_url, exc)
