"""One path: ``firedrop plan`` (the local planner), the service and its clients refuse alike.

Every bad request of the service's table gets the same fields and messages
from the planner in this process, from POST /v1/plans on a real server, from
``FiredropClient`` (the viewer's way to plan: it has no planner of its own) and
from the ``firedrop plan`` command.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from service_harness import API_KEY, REPO, small_request
from test_service_bad_input import CASES

from firedrop.client import FiredropClient, PlanningError
from planner import ScenarioError, check_request

# The node total is the service's own limit (FIREDROP_MAX_NODES_TOTAL), not the schema's.
SHARED = [(name, body) for name, body, _ in CASES if name != "total nodes above the service limit"]
IDS = [name for name, _ in SHARED]


def _local(body) -> list[tuple]:
    with pytest.raises(ScenarioError) as caught:
        check_request(body)
    return [(e.loc, e.message, e.limit) for e in caught.value.errors]


def _served(errors) -> list[tuple]:
    return [(e["loc"], e["message"], e["limit"]) for e in errors]


@pytest.mark.parametrize("body", [body for _, body in SHARED], ids=IDS)
def test_the_service_and_the_planner_refuse_alike(http, body):
    response = http.post("/v1/plans", json=body)
    assert response.status_code == 422, response.text
    assert _served(response.json()["errors"]) == _local(body)


@pytest.mark.parametrize("body", [body for _, body in SHARED if isinstance(body, dict)])
def test_the_client_the_viewer_plans_with_refuses_alike(service, body):
    with FiredropClient(service.url, api_key=API_KEY, timeout=60) as client:
        with pytest.raises(PlanningError) as caught:
            client.plan(body, deadline_s=5)
    assert caught.value.status == 422
    assert [(e.loc, e.message, e.limit) for e in caught.value.problem.errors] == _local(body)


def test_the_viewer_has_no_planner_of_its_own():
    code = "import sys, viewer.app; print('planner' in sys.modules, 'server' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True)
    assert out.stdout.split() == ["False", "False"], out.stderr


CLI_CASES = {
    "unknown nested field": {**small_request(), "vehicle": {"colour": "red"}},
    "immediate with an aim": {
        **small_request(),
        "payload": {"mass_kg": 0.85, "release": {"model": "immediate", "aim": "first"}},
    },
    "fractional nodes": {**small_request(), "nodes": {"approach": 12, "recovery": 12.5}},
    "three at once": {"payload": {"mass_kg": -1}, "start": {"altitude_m": 0}, "colour": 1},
    "T/W below 1": {**small_request(), "payload": {"mass_kg": 2.5}},
}


@pytest.mark.parametrize("body", list(CLI_CASES.values()), ids=list(CLI_CASES))
def test_firedrop_plan_says_what_the_service_says(http, tmp_path, body):
    served = http.post("/v1/plans", json=body).json()["errors"]
    path = tmp_path / "request.json"
    path.write_text(json.dumps(body))
    result = subprocess.run(
        [sys.executable, "-m", "firedrop", "plan", str(path)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 2, result.stderr
    for error in served:
        assert f"{error['loc']}: {error['message']}" in result.stderr
    assert "Extra inputs are not permitted" not in result.stderr
    assert "Traceback" not in result.stderr
