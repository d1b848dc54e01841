"""A stuck-payload-survivable plan over REST: real server, real planner, real HTTP."""

from __future__ import annotations

from service_harness import small_request

from schemas import Plan


def test_post_with_the_failsafe_returns_the_branch_and_survives(http):
    request = small_request(safety={"failsafe": "stuck_payload"}, constraints={"heading_deg": 0.0})
    response = http.post("/v1/plans", params={"deadline_s": 10}, json=request)
    assert response.status_code == 201, response.text
    body = response.json()
    plan = Plan.model_validate(body)
    assert plan.status == "optimal", plan.reason
    assert plan.request.safety.failsafe == "stuck_payload"
    assert plan.verification is not None
    assert body["verification"]["survives_release_failure"] is True
    # On this coarse mesh (12 + 4 branch intervals) the re-flight dips between nodes
    # below h_min = 3 m, never near the terrain.
    assert plan.verification.release_failure.min_clearance_m > 2.0
    assert plan.failsafe_trajectory
    assert plan.failsafe_trajectory[-1].stage == "failsafe"
    assert plan.failsafe_trajectory[0].t_s == plan.trajectory[0].t_s
    # A plan without it carries none.
    plain = http.post("/v1/plans", params={"deadline_s": 10}, json=small_request()).json()
    assert plain["failsafe_trajectory"] is None
