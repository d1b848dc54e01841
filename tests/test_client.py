"""``firedrop.client``: the sync and the async client give the same answers and errors.

Both clients run the same calls against one real ``firedrop serve`` on a free
port (tests/service_harness.py); what the service answers, and every
refusal, must come back the same from either. A scripted transport checks
what no live service does on demand: polling a 202, an HTML error page, a
service that never gets ready.
"""

from __future__ import annotations

import asyncio
import inspect
from collections.abc import Callable, Iterator
from typing import Any

import httpx
import pytest
from service_harness import API_KEY, Server, free_port, serving, small_request

from firedrop.client import AsyncFiredropClient, FiredropClient, PlanningError, PlanPending
from schemas import EnvelopeRequest, Plan, PlanRequest, ReplanRequest, VehicleState

pytestmark = pytest.mark.slow

Use = Callable[[Any], Any]
"""A call on a client, e.g. ``lambda c: c.get_plan(plan_id)``: the same for both."""


@pytest.fixture(scope="module")
def service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    """One worker and one API key: enough to refuse, plan and re-plan."""
    env = {
        "FIREDROP_WORKERS": "1",
        "FIREDROP_API_KEYS": API_KEY,
        "FIREDROP_MAX_DEADLINE_S": "10",
        "FIREDROP_LOG_LEVEL": "warning",
    }
    with serving(tmp_path_factory.mktemp("client") / "data", env=env) as server:
        yield server


def outcome(value: Any) -> Any:
    """What a call gave, comparable across the clients: its answer, or its error."""
    if isinstance(value, PlanningError):
        return ("error", type(value), value.status, value.problem, str(value))
    return ("answer", value)


def run_sync(url: str, use: Use, api_key: str | None = API_KEY, **options: Any) -> Any:
    with FiredropClient(url, api_key=api_key, timeout=60, **options) as client:
        try:
            value = use(client)
            return outcome(list(value) if inspect.isgenerator(value) else value)
        except PlanningError as err:
            return outcome(err)


def run_async(url: str, use: Use, api_key: str | None = API_KEY, **options: Any) -> Any:
    async def main() -> Any:
        async with AsyncFiredropClient(url, api_key=api_key, timeout=60, **options) as client:
            try:
                value = use(client)
                if inspect.isasyncgen(value):
                    return outcome([item async for item in value])
                return outcome(await value)
            except PlanningError as err:
                return outcome(err)

    return asyncio.run(main())


def both(url: str, use: Use, **options: Any) -> tuple[Any, Any]:
    """``use`` through the sync client, then through the async one."""
    return run_sync(url, use, **options), run_async(url, use, **options)


def same(url: str, use: Use, **options: Any) -> Any:
    """Assert that both clients give the same outcome of ``use``; return it."""
    sync, async_ = both(url, use, **options)
    assert sync == async_
    return sync


def substance(plan: Plan) -> dict[str, Any]:
    """A plan without what differs between two plans of one request: id, times, timings."""
    dropped = dict.fromkeys(("id", "created_at", "timings", "replanned_from"), True)
    timings = {"solver": {"wall_ms"}, "risk": {"wall_ms"}}
    conventional = {"risk": {"wall_ms"}}  # the conventional drop's own assessment
    return plan.model_dump(exclude={**dropped, **timings, "conventional": conventional})


# The shared service's longest deadline (10 s), so that a loaded machine does not omit the
# conventional drop from one of two plans that must answer the same (at 5 s, one did).
@pytest.fixture(scope="module")
def stored(service: Server) -> Plan:
    with FiredropClient(service.url, api_key=API_KEY, timeout=60) as client:
        return client.plan(small_request(), deadline_s=10)


def test_reading_calls_answer_the_same(service: Server, stored: Plan) -> None:
    url, plan_id = service.url, stored.id
    assert same(url, lambda c: c.healthz())[1].status == "ok"
    assert same(url, lambda c: c.readyz())[1].ready
    assert same(url, lambda c: c.wait_ready(timeout_s=5))[1].ready
    assert same(url, lambda c: c.get_plan(plan_id))[1] == stored
    assert same(url, lambda c: c.poll(plan_id))[1] == stored
    for format in ("json", "csv", "qgc"):
        assert same(url, lambda c, f=format: c.trajectory(plan_id, format=f, dt=0.1))[1]
    envelope = EnvelopeRequest.model_validate({"payload_mass_kg": 0.85})
    assert same(url, lambda c: c.envelope(envelope))[1].loaded.v_nd_mps


def test_listing_answers_the_same(service: Server, stored: Plan) -> None:
    page = same(service.url, lambda c: c.list_plans(limit=1))[1]
    assert len(page.items) == 1
    every = same(service.url, lambda c: c.iter_plans(limit=1))[1]
    assert stored.id in [p.id for p in every]
    assert len(every) == len(same(service.url, lambda c: c.list_plans(limit=500))[1].items)


def test_writing_calls_answer_the_same(service: Server, stored: Plan) -> None:
    request = PlanRequest.model_validate(small_request())
    sync, async_ = both(service.url, lambda c: c.plan(request, deadline_s=10))
    assert sync[0] == async_[0] == "answer"
    assert substance(sync[1]) == substance(async_[1]) == substance(stored)

    sample = stored.trajectory[len(stored.trajectory) // 5]
    state = VehicleState(
        position_m=sample.position_m, velocity_mps=sample.velocity_mps, pitch_rad=sample.pitch_rad
    )
    replan = ReplanRequest(state=state)
    sync, async_ = both(service.url, lambda c: c.replan(stored.id, replan, deadline_s=10))
    assert substance(sync[1]) == substance(async_[1])
    assert sync[1].replanned_from == async_[1].replanned_from == stored.id

    ids = [answer for _, answer in both(service.url, lambda c: c.submit(request))]
    plans = [same(service.url, lambda c, i=i: c.get_plan(i, wait_s=60))[1] for i in ids]
    assert [plan.id for plan in plans] == ids
    assert substance(plans[0]) == substance(plans[1]) == substance(stored)


def test_a_dem_uploads_the_same_and_a_bad_file_is_refused_the_same(service: Server) -> None:
    from dem_files import ridge, site_tiff

    tiff = site_tiff(ridge, half_m=120.0, step_m=10.0)
    sync, async_ = both(service.url, lambda c: c.upload_terrain(tiff, "egm96", name="ridge"))
    assert sync[0] == async_[0] == "answer"
    assert sync[1].id != async_[1].id  # two uploads, two DEMs
    assert sync[1].name == "ridge" and sync[1].vertical_datum == "egm96"
    assert sync[1].file_bytes == async_[1].file_bytes == len(tiff)
    refused = same(service.url, lambda c: c.upload_terrain(b"not a tiff", "egm96"))
    assert refused[0] == "error" and refused[2] == 422 and "GeoTIFF" in refused[4]
    # Read back by id: the same metadata and the file byte for byte (a viewer loading a
    # saved scenario over this DEM draws it from there).
    dem_id = sync[1].id
    info = same(service.url, lambda c: c.terrain(dem_id))
    assert info[0] == "answer" and info[1] == sync[1]
    tiff_back = same(service.url, lambda c: c.terrain_file(dem_id))
    assert tiff_back == ("answer", tiff)
    missing = same(service.url, lambda c: c.terrain_file("0" * 32))
    assert missing[0] == "error" and missing[2] == 404


def test_deleting_answers_the_same(service: Server) -> None:
    with FiredropClient(service.url, api_key=API_KEY, timeout=60) as client:
        ids = [client.plan(small_request(), deadline_s=5).id for _ in range(2)]
    sync = run_sync(service.url, lambda c: c.delete_plan(ids[0]))
    async_ = run_async(service.url, lambda c: c.delete_plan(ids[1]))
    assert sync == async_ == ("answer", None)
    for plan_id in ids:
        kind, error, status, *_ = same(service.url, lambda c, i=plan_id: c.get_plan(i))
        assert (kind, error, status) == ("error", PlanningError, 404)


def test_refusals_are_the_same_errors(service: Server, stored: Plan) -> None:
    url, missing = service.url, "0" * 32
    state = {"position_m": [0, -30, 20], "velocity_mps": [0, 1, 0], "pitch_rad": 0.0}
    refusals: list[tuple[Use, int]] = [
        (lambda c: c.get_plan(missing), 404),
        (lambda c: c.poll(missing), 404),
        (lambda c: c.trajectory(missing, format="csv"), 404),
        (lambda c: c.delete_plan(missing), 404),
        (lambda c: c.replan(missing, {"state": state}), 404),
        (lambda c: c.plan({"payload": {"mass_kg": -1}}), 422),
        (lambda c: c.plan(small_request(payload={"mass_kg": 5.0})), 422),
        (lambda c: c.envelope({"payload_mass_kg": "heavy"}), 422),
        (lambda c: c.trajectory(stored.id, format="kml"), 422),
        (lambda c: c.list_plans(cursor="not-a-cursor!"), 422),
    ]
    for use, status in refusals:
        kind, error, got, problem, text = same(url, use)
        assert (kind, error, got) == ("error", PlanningError, status), text
        assert problem.title and text
    # Without a key, a write is refused the same way.
    sync, async_ = both(url, lambda c: c.submit(small_request()), api_key=None)
    assert sync == async_ and sync[2] == 401 and "API key" in sync[4]


def test_a_queued_plan_is_pending_for_both(service: Server) -> None:
    # With one worker busy on a large plan, the next one waits in the queue.
    big = small_request(nodes={"approach": 58, "release": 4, "recovery": 58})
    with FiredropClient(service.url, api_key=API_KEY, timeout=60) as client:
        ids = [client.submit(big, deadline_s=10) for _ in range(2)]
        sync, async_ = both(service.url, lambda c: c.get_plan(ids[-1], wait_s=0.0))
        assert sync[:3] == async_[:3] == ("error", PlanPending, 202)
        assert sync[3].title == async_[3].title == "Plan not ready"
        for plan_id in ids:
            client.get_plan(plan_id, wait_s=60)


def test_an_unreachable_service_is_the_same_error() -> None:
    url = f"http://127.0.0.1:{free_port()}"
    outcomes = both(url, lambda c: c.healthz())
    for kind, error, status, problem, _ in outcomes:
        assert (kind, error, status) == ("error", PlanningError, 0)
        assert problem.title == "Cannot reach the firedrop service"
        # httpx words the refusal its own way in each (Errno 111, or "All connection
        # attempts failed"); what the operator should do is the same.
        assert problem.detail.startswith(f"the request to {url} failed: ")
        assert problem.detail.endswith("check the URL and that the service runs")


# A scripted service: what the live one does not do on demand.


class Script:
    """Answers each request from a list of responses; records what was asked."""

    def __init__(self, *answers: httpx.Response | Exception) -> None:
        self.answers = list(answers)
        self.asked: list[tuple[str, str]] = []

    def __call__(self, request: httpx.Request) -> httpx.Response:
        self.asked.append((request.method, str(request.url)))
        answer = self.answers.pop(0)
        if isinstance(answer, Exception):
            raise answer
        return answer


def scripted(
    use: Use, answers: Callable[[], list[httpx.Response | Exception]]
) -> tuple[Any, list[Any]]:
    """Run ``use`` on both clients over the same script: the outcome and the requests.

    ``answers`` makes the script afresh for each client (a response is read once).
    """
    results = []
    for run in (run_sync, run_async):
        script = Script(*answers())
        result = run("http://firedrop.test", use, transport=httpx.MockTransport(script))
        results.append((result, script.asked))
    assert results[0] == results[1]
    return results[0]


def job_answer(plan_id: str, state: str) -> httpx.Response:
    body = {
        "id": plan_id,
        "state": state,
        "kind": "plan",
        "created_at": "2026-12-16T07:00:00Z",
        "deadline_s": 2.0,
        "location": f"/v1/plans/{plan_id}",
    }
    return httpx.Response(202, json=body, headers={"Retry-After": "0"})


def test_a_202_is_polled_until_the_plan_is_there(stored: Plan) -> None:
    plan_id = stored.id
    (kind, plan), asked = scripted(
        lambda c: c.plan(small_request(), deadline_s=2),
        lambda: [
            job_answer(plan_id, "queued"),
            job_answer(plan_id, "running"),
            httpx.Response(200, json=stored.model_dump(mode="json")),
        ],
    )
    assert kind == "answer" and plan == stored
    assert [method for method, _ in asked] == ["POST", "GET", "GET"]
    assert asked[0][1] == "http://firedrop.test/v1/plans?deadline_s=2"
    assert asked[-1][1] == f"http://firedrop.test/v1/plans/{plan_id}"


def test_a_page_that_is_no_problem_becomes_one() -> None:
    page = "<html>\nBad gateway\n</html>"
    (kind, error, status, problem, _), _ = scripted(
        lambda c: c.healthz(), lambda: [httpx.Response(502, text=page)]
    )
    assert (kind, error, status) == ("error", PlanningError, 502)
    assert problem.title == "Bad Gateway" and problem.detail == "<html> Bad gateway </html>"


def test_a_timeout_is_status_0() -> None:
    (kind, error, status, problem, _), _ = scripted(
        lambda c: c.readyz(), lambda: [httpx.ReadTimeout("read timed out")]
    )
    assert (kind, error, status) == ("error", PlanningError, 0)
    assert "timed out" in (problem.detail or "")


def test_waiting_for_readiness_gives_up_with_the_last_reason() -> None:
    down = {"title": "Workers starting", "status": 503}
    (kind, error, status, problem, _), asked = scripted(
        lambda c: c.wait_ready(timeout_s=0.0), lambda: [httpx.Response(503, json=down)]
    )
    assert (kind, error, status) == ("error", PlanningError, 503)
    assert problem.title == "Service not ready" and "Workers starting" in (problem.detail or "")
    assert len(asked) == 1


def test_the_methods_show_their_calls_signature() -> None:
    with FiredropClient("http://firedrop.test") as sync:
        methods = [sync.plan, AsyncFiredropClient("http://firedrop.test").plan]
    for method in methods:
        assert list(inspect.signature(method).parameters) == ["request", "deadline_s", "reuse"]
        assert method.__doc__ and "Plan a drop" in method.__doc__
    assert inspect.iscoroutinefunction(methods[1])


def test_a_problem_says_each_refused_field_once():
    from schemas import FieldError, Problem

    scenario = PlanningError(
        422,
        Problem(
            title="Scenario not flyable",
            status=422,
            detail="the planner cannot fly this scenario: payload.mass_kg: cannot hover",
            errors=[FieldError(loc="payload.mass_kg", message="cannot hover", value=5.0)],
        ),
    )
    assert str(scenario).count("payload.mass_kg: cannot hover") == 1
    assert str(scenario).startswith("Scenario not flyable (HTTP 422): the planner cannot fly")
    invalid = PlanningError(
        422,
        Problem(
            title="Invalid request",
            status=422,
            detail="2 field(s) need attention: a, b",
            errors=[FieldError(loc="a", message="too big"), FieldError(loc="b", message="bad")],
        ),
    )
    assert str(invalid).splitlines()[1:] == ["  a: too big", "  b: bad"]


def sortie_job_answer(done: int) -> httpx.Response:
    body = {
        "id": "s1",
        "state": "running",
        "created_at": "2026-12-24T07:00:00Z",
        "location": "/v1/sorties/s1",
        "drops_total": 3,
        "drops_done": done,
    }
    return httpx.Response(202, json=body, headers={"Location": "/v1/sorties/s1"})


def test_a_sortie_is_submitted_then_polled_until_it_is_planned() -> None:
    from schemas import Sortie, SortieJob, SortieRequest
    from schemas.service.sortie import EXAMPLE

    planned = {
        "id": "s1",
        "status": "failed",
        "request": EXAMPLE,
        "origin": {"lat_deg": 50.0755, "lon_deg": 14.4378},
        "line_length_m": 300.0,
        "spacing_m": 100.0,
        "drops": [],
        "timeline": [],
        "covered_m": 0.0,
        "duration_s": 0.0,
        "rate_m_per_h": 0.0,
        "exposure_s": 0.0,
        "limits": {
            "limiting": "transit",
            "transit_s": 0.0,
            "refill_s": 0.0,
            "manoeuvre_s": 0.0,
            "words": "none flown",
        },
    }
    request = SortieRequest.model_validate(EXAMPLE)
    (kind, job), asked = scripted(
        lambda c: c.submit_sortie(request, deadline_s=8), lambda: [sortie_job_answer(0)]
    )
    assert kind == "answer" and isinstance(job, SortieJob) and job.drops_total == 3
    assert asked == [("POST", "http://firedrop.test/v1/sorties?deadline_s=8")]
    (kind, running), _ = scripted(lambda c: c.poll_sortie("s1"), lambda: [sortie_job_answer(1)])
    assert isinstance(running, SortieJob) and running.drops_done == 1
    (kind, sortie), asked = scripted(
        lambda c: c.poll_sortie("s1"), lambda: [httpx.Response(200, json=planned)]
    )
    assert isinstance(sortie, Sortie) and sortie.id == "s1"
    assert asked == [("GET", "http://firedrop.test/v1/sorties/s1")]
