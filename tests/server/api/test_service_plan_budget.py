"""A plan whose deadline fits its search but not the work after it is answered, not killed.

A real ``firedrop serve`` with one worker and a kill grace of 1 s: 5000 risk samples
take at least 1.5 s (0.3 ms each on the reference machine), so before the budget a
0.5 s plan that ran them was killed and answered 504. Now the plan is 201, and
``omitted`` says that the risk and the conventional drop were left out and why.
"""

from __future__ import annotations

import httpx
import pytest
from service_harness import API_KEY, serving, small_request

HEADERS = {"X-API-Key": API_KEY}


@pytest.fixture(scope="module")
def strict_server(tmp_path_factory):
    env = {
        "FIREDROP_API_KEYS": API_KEY,
        "FIREDROP_WORKERS": "1",
        "FIREDROP_KILL_GRACE_S": "1",
        "FIREDROP_MAX_NODES_TOTAL": "120",
    }
    with serving(tmp_path_factory.mktemp("budget") / "data", env=env) as server:
        yield server


def _plan(server, request: dict, deadline_s: float) -> httpx.Response:
    return httpx.post(
        server.url + "/v1/plans",
        params={"deadline_s": deadline_s},
        json=request,
        headers=HEADERS,
        timeout=60,
    )


def test_a_short_deadline_answers_the_plan_without_the_extras(strict_server):
    # The small shapes built and solved once, so the 0.5 s search finds its plan.
    quiet = small_request(risk={"samples": 0}, conventional={"enabled": False})
    assert _plan(strict_server, quiet, 10.0).status_code == 201
    pids = strict_server.worker_pids()

    answer = _plan(strict_server, small_request(risk={"samples": 5000}), 0.5)
    assert answer.status_code == 201, answer.text
    plan = answer.json()
    assert plan["status"] == "optimal", plan["reason"]
    assert plan["risk"] is None and plan["conventional"] is None
    reasons = {o["part"]: o["reason"] for o in plan["omitted"]}
    assert set(reasons) == {"risk", "conventional"}
    assert "5000 samples" in reasons["risk"] and "deadline_s" in reasons["risk"]
    assert "conventional.enabled" in reasons["conventional"]
    # Stored as answered, and no worker was stopped for it.
    stored = httpx.get(f"{strict_server.url}/v1/plans/{plan['id']}", timeout=30).json()
    assert stored["omitted"] == plan["omitted"]
    assert strict_server.worker_pids() == pids
    metrics = httpx.get(strict_server.url + "/metrics", timeout=30).text
    assert 'firedrop_worker_restarts_total{reason="deadline"} 1.0' not in metrics


def test_a_plan_with_time_carries_its_risk_and_no_omission(strict_server):
    answer = _plan(strict_server, small_request(risk={"samples": 100}), 10.0)
    assert answer.status_code == 201, answer.text
    plan = answer.json()
    assert plan["omitted"] == []
    assert plan["risk"]["samples"] == 100
    assert plan["conventional"]["status"] in ("optimal", "infeasible", "solver_failed")
