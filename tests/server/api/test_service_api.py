"""The REST API end to end: real server, real planner, real HTTP."""

from __future__ import annotations

import math
import time
from datetime import UTC, datetime, timedelta

import httpx
import pytest
from service_harness import API_KEY, OTHER_KEY, free_port, small_request

from firedrop.client import FiredropClient, PlanningError
from schemas import Plan, PlanJob, PlanRequest, Problem, ReplanRequest, VehicleState

PROBLEM = "application/problem+json"


def test_plan_round_trip(client, http):
    request = PlanRequest.model_validate(small_request())
    # Solved, not answered from the store: other tests plan the same request.
    plan = client.plan(request, deadline_s=4, reuse=False)
    assert plan.status == "optimal", plan.reason
    assert plan.id and plan.created_at is not None
    assert plan.request == request
    assert plan.trajectory and plan.release is not None
    assert plan.timings is not None and plan.timings.solve_ms > 0
    assert plan.timings.total_ms >= plan.timings.solve_ms
    # The stored plan is the one that was answered, byte for byte in substance.
    stored = client.get_plan(plan.id)
    assert stored.model_dump() == plan.model_dump()
    response = http.get(f"/v1/plans/{plan.id}")
    assert response.status_code == 200
    assert response.headers["content-type"].startswith("application/json")


def test_post_answers_201_with_location(http):
    response = http.post("/v1/plans", json=small_request())
    assert response.status_code == 201
    body = Plan.model_validate(response.json())
    assert response.headers["location"] == f"/v1/plans/{body.id}"


def test_async_job_answers_202_then_the_plan(http):
    response = http.post("/v1/plans", params={"wait": "false"}, json=small_request())
    assert response.status_code == 202
    job = PlanJob.model_validate(response.json())
    assert response.headers["location"] == job.location == f"/v1/plans/{job.id}"
    assert job.state in ("queued", "running")
    assert int(response.headers["retry-after"]) >= 1
    seen = set()
    give_up = time.monotonic() + 60
    while time.monotonic() < give_up:
        poll = http.get(job.location)
        seen.add(poll.status_code)
        if poll.status_code == 200:
            plan = Plan.model_validate(poll.json())
            assert plan.id == job.id and plan.status == "optimal"
            break
        assert poll.status_code == 202, poll.text
        assert PlanJob.model_validate(poll.json()).state in ("queued", "running")
        time.sleep(0.05)
    else:
        pytest.fail("the async plan never became ready")
    assert 200 in seen


def test_client_submit_and_wait(client):
    plan_id = client.submit(small_request())
    plan = client.get_plan(plan_id, wait_s=60)
    assert plan.id == plan_id


def test_infeasible_plan_is_a_201_answer_with_a_reason(http):
    # Too close and too low to dive, release and recover above 20 m of clearance.
    request = small_request(
        start={"distance_m": 3.0, "altitude_m": 21.0},
        constraints={"min_clearance_m": 20.0, "heading_deg": 0.0},
    )
    response = http.post("/v1/plans", json=request)
    if response.status_code == 422:
        # The planner's fast checks may already refuse it: then it names the field.
        problem = Problem.model_validate(response.json())
        assert problem.errors and problem.errors[0].loc
        return
    assert response.status_code == 201, response.text
    plan = Plan.model_validate(response.json())
    if plan.status != "optimal":
        assert plan.reason


def test_replan_from_the_vehicle_state(client):
    plan = client.plan(small_request(), deadline_s=4)
    sample = plan.trajectory[len(plan.trajectory) // 5]
    state = VehicleState(
        position_m=sample.position_m, velocity_mps=sample.velocity_mps, pitch_rad=sample.pitch_rad
    )
    replanned = client.replan(plan.id, ReplanRequest(state=state), deadline_s=4)
    assert replanned.id != plan.id
    assert replanned.replanned_from == plan.id
    assert replanned.status == "optimal", replanned.reason
    assert replanned.heading_deg == pytest.approx(plan.heading_deg, abs=1e-6)
    start = replanned.trajectory[0].position_m
    assert math.dist(start, sample.position_m) < 0.5
    assert client.get_plan(replanned.id).replanned_from == plan.id
    # A re-plan is stored with its solution too, so it can be re-planned in turn (MPC).
    later = replanned.trajectory[len(replanned.trajectory) // 10]
    again = client.replan(
        replanned.id,
        {
            "state": {
                "position_m": later.position_m,
                "velocity_mps": later.velocity_mps,
                "pitch_rad": later.pitch_rad,
            }
        },
        deadline_s=4,
    )
    assert again.status == "optimal" and again.replanned_from == replanned.id


def test_replan_with_new_wind(client):
    plan = client.plan(small_request(), deadline_s=4)
    sample = plan.trajectory[len(plan.trajectory) // 5]
    request = ReplanRequest.model_validate(
        {
            "state": {
                "position_m": sample.position_m,
                "velocity_mps": sample.velocity_mps,
                "pitch_rad": sample.pitch_rad,
            },
            "wind": {"speed_mps": 0.5, "from_bearing_deg": 90.0},
        }
    )
    replanned = client.replan(plan.id, request, deadline_s=4)
    assert replanned.request.environment.wind.speed_mps == 0.5


def test_replan_of_a_missing_plan_is_404(client):
    state = {"position_m": [0, -30, 20], "velocity_mps": [0, 1, 0], "pitch_rad": 0.0}
    with pytest.raises(PlanningError) as err:
        client.replan("0" * 32, {"state": state})
    assert err.value.status == 404


def test_list_is_newest_first_and_paginates(client):
    ids = [client.plan(small_request(), deadline_s=4).id for _ in range(3)]
    first = client.list_plans(limit=2)
    assert [p.id for p in first.items] == ids[::-1][:2]
    assert first.next_cursor
    second = client.list_plans(limit=2, cursor=first.next_cursor)
    assert second.items[0].id == ids[0]
    everything = [p.id for p in client.iter_plans(limit=2)]
    assert len(everything) == len(set(everything))
    assert everything[:3] == ids[::-1]
    assert all(p.release_model == "immediate" for p in first.items)


def test_list_filters_by_time_and_status(client):
    before = datetime.now(UTC)
    plan = client.plan(small_request(), deadline_s=4)
    recent = client.list_plans(since=before - timedelta(milliseconds=1))
    assert plan.id in [p.id for p in recent.items]
    older = client.list_plans(until=before - timedelta(milliseconds=1))
    assert plan.id not in [p.id for p in older.items]
    failed = client.list_plans(status="solver_failed", limit=500)
    assert plan.id not in [p.id for p in failed.items]


def test_bad_cursor_is_422_naming_cursor(http):
    response = http.get("/v1/plans", params={"cursor": "not-a-cursor!"})
    assert response.status_code == 422
    assert response.json()["errors"][0]["loc"] == "cursor"


def test_delete(client, http):
    plan = client.plan(small_request(), deadline_s=4)
    client.delete_plan(plan.id)
    with pytest.raises(PlanningError) as err:
        client.get_plan(plan.id)
    assert err.value.status == 404
    assert http.delete(f"/v1/plans/{plan.id}").status_code == 404


def test_envelope_matches_the_papers_formulas(client):
    figures = client.envelope({"payload_mass_kg": 0.85})
    f, m, g, k = 40.8, 3.87, 9.80665, 0.17
    theta = math.acos(m * g / f)
    assert figures.loaded.theta_nd_rad == pytest.approx(theta, rel=1e-3)
    assert figures.loaded.v_nd_mps == pytest.approx(math.sqrt(f * math.sin(theta) / k), rel=1e-3)
    assert figures.loaded.v_max_mps == pytest.approx(math.sqrt(f / k), rel=1e-3)


def test_health_and_readiness(client):
    assert client.healthz().status == "ok"
    readiness = client.readyz()
    assert readiness.ready and readiness.store == "ok"
    assert readiness.workers_ready == 2 == len(readiness.workers)
    assert [w.slot for w in readiness.workers] == list(range(len(readiness.workers)))
    # The compiled solvers are reported; the suite turns the background compile off.
    assert readiness.solvers is not None and readiness.solvers.state == "off"


def test_metrics_exposes_requests_solves_queue_plans_restarts(http, client):
    client.plan(small_request(), deadline_s=4)
    text = http.get("/metrics").text
    for name in (
        "firedrop_http_requests_total",
        "firedrop_http_request_duration_seconds_bucket",
        "firedrop_solve_duration_seconds_count",
        "firedrop_queue_depth",
        'firedrop_plans_total{status="optimal"}',
        "firedrop_worker_restarts_total",
        "firedrop_workers_ready 2.0",
    ):
        assert name in text, name
    # Route templates, not raw paths: ids must not become label values.
    assert 'route="/v1/plans/{plan_id}"' in text


def test_openapi_docs_are_served(http):
    schema = http.get("/openapi.json").json()
    assert {
        "/v1/plans",
        "/v1/plans/{plan_id}",
        "/v1/plans/{plan_id}/replan",
        "/v1/plans/{plan_id}/trajectory",
        "/v1/envelope",
    } <= set(schema["paths"])
    assert http.get("/docs").status_code == 200


# Security.


@pytest.mark.parametrize(
    "method,path",
    [
        ("POST", "/v1/plans"),
        ("DELETE", "/v1/plans/" + "0" * 32),
        ("POST", "/v1/plans/" + "0" * 32 + "/replan"),
    ],
)
def test_writes_need_a_key(service, method, path):
    response = httpx.request(method, service.url + path, json=small_request(), timeout=30)
    assert response.status_code == 401
    assert response.headers["content-type"] == PROBLEM
    assert "X-API-Key" in response.json()["detail"]
    assert response.headers["www-authenticate"].startswith("Bearer")


def test_a_wrong_key_is_refused(service):
    response = httpx.post(
        service.url + "/v1/plans", json=small_request(), headers={"X-API-Key": "guess"}, timeout=30
    )
    assert response.status_code == 401
    assert response.json()["title"] == "API key rejected"


def test_bearer_and_every_configured_key_work(service):
    response = httpx.post(
        service.url + "/v1/plans",
        json=small_request(),
        headers={"Authorization": f"Bearer {OTHER_KEY}"},
        timeout=60,
    )
    assert response.status_code == 201, response.text


def test_reads_need_no_key(service, client):
    plan = client.plan(small_request(), deadline_s=4)
    assert httpx.get(f"{service.url}/v1/plans/{plan.id}", timeout=30).status_code == 200
    assert httpx.get(f"{service.url}/v1/plans", timeout=30).status_code == 200


def test_cors_is_off_by_default(service):
    response = httpx.options(
        service.url + "/v1/plans",
        headers={"Origin": "https://evil.example", "Access-Control-Request-Method": "POST"},
        timeout=30,
    )
    assert "access-control-allow-origin" not in response.headers
    get = httpx.get(service.url + "/v1/plans", headers={"Origin": "https://evil.example"})
    assert "access-control-allow-origin" not in get.headers


def test_body_size_limit_is_413_problem(http):
    huge = {"payload": {"mass_kg": 0.85}, "padding": "x" * 400_000}
    response = http.post("/v1/plans", json=huge)
    assert response.status_code == 413
    assert response.headers["content-type"] == PROBLEM
    assert "at most" in response.json()["detail"]


def test_chunked_body_above_the_limit_is_413(http):
    def chunks():
        for _ in range(100):
            yield b" " * 10_000

    response = http.post(
        "/v1/plans", content=chunks(), headers={"Content-Type": "application/json"}
    )
    assert response.status_code == 413


def test_unknown_routes_and_methods_are_problems(service):
    missing = httpx.get(service.url + "/v1/nothing-here", timeout=30)
    assert missing.status_code == 404 and missing.headers["content-type"] == PROBLEM
    assert Problem.model_validate(missing.json()).status == 404
    wrong = httpx.put(service.url + "/v1/plans", timeout=30)
    assert wrong.status_code == 405 and wrong.headers["content-type"] == PROBLEM


def test_client_error_reads_like_an_operator_message(client):
    with pytest.raises(PlanningError) as err:
        client.plan({"payload": {"mass_kg": -1.0}, "nodez": 1})
    text = str(err.value)
    assert err.value.status == 422
    assert err.value.problem.status == 422
    assert "payload.mass_kg: must be at least 0.001" in text
    assert "nodez: is not a known field" in text


def test_client_without_a_key_gets_a_readable_401(service):
    with FiredropClient(service.url) as anonymous, pytest.raises(PlanningError) as err:
        anonymous.plan(small_request())
    assert err.value.status == 401
    assert "API key" in str(err.value)


def test_unreachable_service_is_status_0():
    with FiredropClient(f"http://127.0.0.1:{free_port()}", timeout=2) as nowhere:
        with pytest.raises(PlanningError) as err:
            nowhere.healthz()
    assert err.value.status == 0
    assert "Cannot reach" in str(err.value)


def test_async_client_round_trip(service):
    import asyncio

    from firedrop.client import AsyncFiredropClient

    async def main() -> None:
        async with AsyncFiredropClient(service.url, api_key=API_KEY, timeout=60) as c:
            plan = await c.plan(small_request(), deadline_s=4)
            assert (await c.get_plan(plan.id)).id == plan.id
            job_id = await c.submit(small_request())
            assert (await c.get_plan(job_id, wait_s=60)).status == "optimal"
            text = await c.trajectory(plan.id, "csv", 0.1)
            assert text.startswith("t_s,")
            assert (await c.readyz()).ready
            page = await c.list_plans(limit=1)
            assert len(page.items) == 1

    asyncio.run(main())


def test_deleting_a_queued_plan_cancels_it(http):
    # Two plans keep both workers busy for a while; the last of four waits in the queue.
    big = small_request(nodes={"approach": 58, "release": 4, "recovery": 58})
    ids = [
        http.post("/v1/plans", params={"wait": "false"}, json=big).json()["id"] for _ in range(4)
    ]
    assert http.get(f"/v1/plans/{ids[-1]}").json()["state"] == "queued"
    assert http.delete(f"/v1/plans/{ids[-1]}").status_code == 204
    assert http.get(f"/v1/plans/{ids[-1]}").status_code == 404
    for plan_id in ids[:-1]:
        give_up = time.monotonic() + 120
        while http.get(f"/v1/plans/{plan_id}").status_code == 202 and time.monotonic() < give_up:
            time.sleep(0.1)
        assert http.get(f"/v1/plans/{plan_id}").status_code == 200
