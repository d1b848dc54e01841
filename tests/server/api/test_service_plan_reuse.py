"""Identical plan requests answered from the store, against a real server on each real store.

One server per store kind (SQLite in a temporary directory, a fresh database
on the session's PostgreSQL server), one worker. Whether a worker solved a
request is read from the server's own metrics: the solve histogram's count
moves only when a worker ran a plan.
"""

from __future__ import annotations

import concurrent.futures
import copy
import re
from collections.abc import Iterator

import httpx
import pytest
from service_harness import API_KEY, Server, serving, small_request

REUSED = "firedrop-reused-from"
DEADLINE = {"deadline_s": 8}


@pytest.fixture(scope="module", params=["sqlite", "postgres"])
def reuse_server(request, tmp_path_factory) -> Iterator[Server]:
    env = {
        "FIREDROP_API_KEYS": API_KEY,
        "FIREDROP_MAX_DEADLINE_S": "10",
        "FIREDROP_PLAN_REUSE": "true",  # the suite turns it off (tests/conftest.py)
    }
    if request.param == "postgres":
        env["FIREDROP_DATABASE_URL"] = request.getfixturevalue("pg_cluster").create_database()
    with serving(tmp_path_factory.mktemp(f"reuse-{request.param}") / "data", env=env) as server:
        # Build the small shape's problems first: a plan that builds them may run out of
        # its deadline (then it is rightly never answered again, and the tests would not
        # see a repeat). Polled, so a loaded machine's slow first plan is waited for.
        job = server.post_plan(fresh(), wait="false", **DEADLINE)
        assert job.status_code == 202, job.text
        warm = server.answer(job, timeout_s=300)
        assert warm.status_code == 200, warm.text
        yield server


@pytest.fixture
def http(reuse_server) -> Iterator[httpx.Client]:
    with httpx.Client(base_url=reuse_server.url, headers={"X-API-Key": API_KEY}, timeout=120) as c:
        yield c


def metric(http: httpx.Client, name: str) -> float:
    """One sample of the server's /metrics (0 when it has none yet)."""
    found = re.search(rf"^{re.escape(name)} (\S+)$", http.get("/metrics").text, re.MULTILINE)
    return float(found.group(1)) if found else 0.0


def solves(http: httpx.Client) -> float:
    return metric(http, 'firedrop_solve_duration_seconds_count{kind="plan"}')


def plan(http: httpx.Client, body: dict, **params) -> httpx.Response:
    response = http.post("/v1/plans", params={**DEADLINE, **params}, json=body)
    assert response.status_code == 201, response.text
    return response


def fresh(**overrides) -> dict:
    """A quick request: small nodes, no Monte Carlo, no conventional drop."""
    return small_request(risk={"samples": 0}, conventional={"enabled": False}, **overrides)


def test_the_second_identical_request_is_answered_from_the_store(http):
    body = fresh(environment={"wind": {"speed_mps": 1.25, "from_bearing_deg": 30.0}}, name="ops 1")
    first = plan(http, body)
    solved = first.json()
    assert solved["status"] == "optimal" and solved["omitted"] == [], solved.get("reason")
    assert REUSED not in first.headers
    before, hits = solves(http), metric(http, "firedrop_plans_reused_total")

    # Another operator, another deadline, the same drop spelled differently: the
    # defaults written out, the fields in another order.
    spelled = dict(reversed(list(copy.deepcopy(body).items())))
    spelled["name"] = "ops 2"
    spelled["weights"] = {"time": 1.0, "release_altitude": 1.0, "release_speed": 1.0}
    spelled["vehicle"] = {"mass_kg": 3.02, "pitch_gain_per_s": 4}
    again = plan(http, spelled, deadline_s=7)
    answer = again.json()

    assert solves(http) == before, "a worker solved the repeat"
    assert metric(http, "firedrop_plans_reused_total") == hits + 1
    assert again.headers[REUSED] == solved["id"]
    assert answer["id"] != solved["id"] and again.headers["location"] == f"/v1/plans/{answer['id']}"
    assert answer["request"]["name"] == "ops 2"
    assert answer["timings"]["solve_ms"] == 0 and answer["timings"]["queue_ms"] == 0
    for field in ("status", "heading_deg", "trajectory", "solution", "solver", "verification"):
        assert answer[field] == solved[field], field
    # The answer is a plan of its own in the store: read back, listed, deleted on its own.
    read_back = http.get(again.headers["location"])
    assert read_back.json() == answer and read_back.headers[REUSED] == solved["id"]
    assert REUSED not in http.get(first.headers["location"]).headers
    listed = {p["id"] for p in http.get("/v1/plans", params={"limit": 10}).json()["items"]}
    assert {solved["id"], answer["id"]} <= listed
    assert http.delete(f"/v1/plans/{answer['id']}").status_code == 204
    assert http.get(f"/v1/plans/{solved['id']}").status_code == 200


def test_a_repeat_of_a_repeat_names_the_plan_that_was_solved(http):
    body = fresh(start={"distance_m": 38.0, "altitude_m": 25.0})
    solved = plan(http, body).json()["id"]
    second = plan(http, body)
    assert second.headers[REUSED] == solved
    # Deleting the solved plan leaves its solve in the copy, which answers the next repeat.
    assert http.delete(f"/v1/plans/{solved}").status_code == 204
    before = solves(http)
    third = plan(http, body)
    assert third.headers[REUSED] == solved and solves(http) == before


def test_repeats_sent_while_the_first_is_solved_wait_for_its_solve(http, reuse_server):
    body = fresh(environment={"wind": {"speed_mps": 2.25, "from_bearing_deg": 300.0}})
    before, hits = solves(http), metric(http, "firedrop_plans_reused_total")
    repeats = 4

    def send(_: int) -> httpx.Response:
        with httpx.Client(base_url=reuse_server.url, headers=http.headers, timeout=120) as c:
            return c.post("/v1/plans", params=DEADLINE, json=body)

    # All in flight together: one worker, so without the wait each would queue and solve.
    with concurrent.futures.ThreadPoolExecutor(repeats) as threads:
        answers = list(threads.map(send, range(repeats)))
    assert [a.status_code for a in answers] == [201] * repeats, [a.text for a in answers]
    solved = [a for a in answers if REUSED not in a.headers]
    assert len(solved) == 1, "the repeats in flight were solved again"
    assert {a.headers[REUSED] for a in answers if a not in solved} == {solved[0].json()["id"]}
    assert solves(http) == before + 1
    assert metric(http, "firedrop_plans_reused_total") == hits + repeats - 1
    assert len({a.json()["id"] for a in answers}) == repeats


def test_reuse_false_solves_again(http):
    body = fresh(environment={"wind": {"speed_mps": 0.75, "from_bearing_deg": 200.0}})
    plan(http, body)
    before = solves(http)
    again = plan(http, body, reuse="false")
    assert REUSED not in again.headers and solves(http) == before + 1
    assert again.json()["timings"]["solve_ms"] > 0


def test_wait_false_always_queues_a_job(http):
    body = fresh(environment={"wind": {"speed_mps": 0.5, "from_bearing_deg": 10.0}})
    plan(http, body)
    response = http.post("/v1/plans", params={**DEADLINE, "wait": "false"}, json=body)
    assert response.status_code == 202 and REUSED not in response.headers


@pytest.mark.parametrize(
    "change",
    [
        {"payload": {"mass_kg": 0.80}},
        {"environment": {"wind": {"speed_mps": 1.0, "from_bearing_deg": 91.0}}},
        {"start": {"distance_m": 40.0, "altitude_m": 26.0}},
        {"weights": {"time": 1.5}},
        {"target": {"lat_deg": 50.0755, "lon_deg": 14.4378, "alt_m": 250.0}},
    ],
    ids=["payload", "wind", "start", "weights", "target"],
)
def test_a_request_that_differs_in_a_planning_field_is_solved_again(http, change):
    base = fresh(environment={"wind": {"speed_mps": 1.0, "from_bearing_deg": 90.0}})
    plan(http, base)
    before = solves(http)
    changed = plan(http, {**base, **change})
    assert REUSED not in changed.headers and solves(http) == before + 1


def test_a_plan_that_is_not_optimal_is_never_answered_again(http):
    # Too close and too low to dive, release and pull out above 6 m: infeasible.
    body = fresh(
        start={"distance_m": 5.0, "altitude_m": 8.0},
        constraints={"min_clearance_m": 6.0, "heading_deg": 0.0},
    )
    first = plan(http, body).json()
    assert first["status"] != "optimal"
    before = solves(http)
    again = plan(http, body)
    assert REUSED not in again.headers and solves(http) == before + 1


def test_a_plan_that_left_its_monte_carlo_out_is_never_answered_again(http):
    # 5000 samples take about 1.5 s: not in what the shortest deadline leaves after the solve.
    body = small_request(risk={"samples": 5000, "seed": 7}, conventional={"enabled": False})
    first = plan(http, body, deadline_s=0.5).json()
    assert first["status"] == "optimal" and [o["part"] for o in first["omitted"]] == ["risk"]
    before = solves(http)
    again = plan(http, body, deadline_s=0.5)
    assert REUSED not in again.headers and solves(http) == before + 1
