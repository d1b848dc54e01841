"""No valid request gets a 500: the risk and safety options, drawn by hypothesis, against
the suite's shared server.

Before, ``risk.replan_hz`` with a deadline too short for its re-planning closed loop
made the planner list ``risk.closed_loop_replanning`` in ``omitted``, which the schema
did not allow: the service answered 500 "the planner returned an invalid plan".
"""

from __future__ import annotations

import httpx
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from service_harness import small_request

import schemas

risk = st.fixed_dictionaries(
    {},
    optional={
        "samples": st.sampled_from([0, 2, 50, 500, schemas.MAX_RISK_SAMPLES]),
        "seed": st.integers(0, 2**32 - 1),
        "replan_hz": st.sampled_from([0.0, 0.7, 2.0, schemas.MAX_REPLAN_HZ]),
        "replan_samples": st.integers(2, schemas.MAX_REPLAN_SAMPLES),
    },
)
safety = st.fixed_dictionaries(
    {},
    optional={
        "failsafe": st.sampled_from(["none", "stuck_payload"]),
        "max_ground_contact_probability": st.sampled_from([None, 1e-3, 0.05, 0.5]),
        "confidence": st.sampled_from([0.5, 0.95, 0.999]),
    },
)


@settings(
    max_examples=10,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(risk=risk, safety=safety, conventional=st.booleans())
@example(risk={"replan_samples": 68, "replan_hz": 0.7}, safety={}, conventional=True)
def test_risk_and_safety_options_never_answer_500(http, risk, safety, conventional):
    body = small_request(risk=risk, safety=safety, conventional={"enabled": conventional})
    answer = http.post("/v1/plans", params={"reuse": "false", "deadline_s": 1.0}, json=body)
    assert answer.status_code != 500, answer.text
    if answer.status_code == 201:
        schemas.Plan.model_validate(answer.json())
    elif answer.status_code >= 400:
        # A refusal is a problem that says what to change (a 504 on a loaded machine is
        # the documented deadline overrun, never a planner bug).
        assert answer.headers["content-type"] == "application/problem+json", answer.text
        assert answer.status_code in (422, 503, 504), answer.text


def test_the_issue_request_is_answered_with_its_omission(service):
    body = {"risk": {"replan_samples": 68, "replan_hz": 0.7}, "payload": {"mass_kg": 0.85}}
    body["nodes"] = small_request()["nodes"]
    answer = service.post_plan(body, reuse="false", deadline_s=1.0)
    assert answer.status_code == 201, answer.text
    parts = {o["part"] for o in answer.json()["omitted"]}
    assert "risk.closed_loop_replanning" in parts
    assert httpx.get(service.url + "/readyz", timeout=10).status_code == 200
