"""The Ray solver pool under a real ``firedrop serve``, on a real two-node loopback cluster.

The service joins the session's cluster (``FIREDROP_POOL=ray``,
``FIREDROP_RAY_ADDRESS``) with one actor: each warm-up (after every kill) costs
a core for seconds. Each test drives it over HTTP as a ground station would, and
breaks it the way a cluster breaks: an actor killed mid-solve (retried once,
answered), killed again on the retry (a clear 500), a plan past its deadline
(504, the actor replaced), the actor busy and no queue left (503 with Retry-After).
"""

from __future__ import annotations

import concurrent.futures
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest
from cluster import actor_pids
from service_harness import API_KEY, REPO, SMALL_NODES, WARM_UP_NODES, Server, serving

# The small node counts: built by every actor's warm-up (the cluster's nodes run with
# FIREDROP_WARM_UP_NODES, tests/ray/cluster.py), so a restarted actor plans it at once.
LIGHT = {"payload": {"mass_kg": 0.85}, "nodes": dict(SMALL_NODES), "risk": {"samples": 0}}
# The same plan and a Monte Carlo of 5000 samples after it: seconds of one actor's time
# with nothing to build (a build would move the kill time on), about 1.1 s of CPU unloaded
# (0.9 s at the default nodes: the samples, not the nodes, take the time).
SLOW = LIGHT | {"risk": {"samples": 5000}}
# A shape no warm-up built, whose solve alone takes seconds.
HEAVY = {
    "payload": {"mass_kg": 0.85, "release": {"model": "bucket"}},
    "nodes": {"approach": 190, "release": 20, "recovery": 190},
    "environment": {"wind": {"speed_mps": 3.0, "from_bearing_deg": 135.0}},
    "risk": {"samples": 0},
}


@pytest.fixture(scope="module")
def ray_server(ray_cluster, tmp_path_factory):
    env = {
        "FIREDROP_POOL": "ray",
        "FIREDROP_RAY_ADDRESS": ray_cluster.address,
        "FIREDROP_WORKERS": "1",
        "FIREDROP_QUEUE_LIMIT": "0",
        "FIREDROP_API_KEYS": API_KEY,
        "FIREDROP_KILL_GRACE_S": "0",
        "FIREDROP_MAX_DEADLINE_S": "60",
        "FIREDROP_MAX_NODES_TOTAL": "600",
    }
    with serving(tmp_path_factory.mktemp("ray") / "data", env=env, log_name="ray.log") as server:
        yield server


def _post(server: Server, body: dict, **params) -> httpx.Response:
    return server.post_plan(body, timeout_s=600, **params)


def _answer(server: Server, response: httpx.Response) -> httpx.Response:
    """The final answer: a 202 (the wait ended while Ray restarted the actor) is polled."""
    return server.answer(response, timeout_s=600)


def _solving_actor(other_than: int | None = None, timeout_s: float = 120.0) -> int:
    """The pid of an actor running ``solve`` now (not ``other_than``)."""
    give_up = time.monotonic() + timeout_s
    while time.monotonic() < give_up:
        pids = [pid for pid in actor_pids("solve") if pid != other_than]
        if pids:
            return pids[0]
        time.sleep(0.005)
    raise AssertionError("no actor took the request")


def _restarts(server: Server, reason: str) -> float:
    for line in httpx.get(server.url + "/metrics", timeout=10).text.splitlines():
        if line.startswith(f'firedrop_worker_restarts_total{{reason="{reason}"}}'):
            return float(line.split()[-1])
    return 0.0


def test_a_plan_round_trip_through_ray_actors(ray_server):
    answer = _post(ray_server, LIGHT, deadline_s=30)
    assert answer.status_code == 201, answer.text
    plan = answer.json()
    assert plan["status"] == "optimal"
    stored = httpx.get(f"{ray_server.url}/v1/plans/{plan['id']}", timeout=10)
    assert stored.status_code == 200 and stored.json()["release"] == plan["release"]
    # The solver is a Ray actor on the cluster, not a child of the service.
    actors = actor_pids()
    assert len(actors) == 1, actors
    assert not set(actors) & set(ray_server.children())
    # It warmed up the suite's small problems (LIGHT's), from its raylet's environment.
    environ = Path(f"/proc/{actors[0]}/environ").read_bytes().split(b"\0")
    assert f"FIREDROP_WARM_UP_NODES={WARM_UP_NODES}".encode() in environ
    assert "solver actor 0 (pid" in ray_server.log() and "ready" in ray_server.log()


def test_an_actor_killed_mid_solve_is_restarted_and_the_plan_retried(ray_server):
    before = _restarts(ray_server, "crashed")
    with concurrent.futures.ThreadPoolExecutor(1) as threads:
        heavy = threads.submit(_post, ray_server, SLOW, deadline_s=60)
        victim = _solving_actor()
        os.kill(victim, signal.SIGKILL)
        answer = _answer(ray_server, heavy.result(600))

    # 201, or 200 from the poll when the wait ended while Ray restarted the actor.
    assert answer.status_code in (200, 201), answer.text[:2000]
    assert answer.json()["status"] == "optimal"
    assert answer.json()["risk"]["samples"] == 5000
    assert victim not in actor_pids()
    assert _restarts(ray_server, "crashed") == before + 1
    assert "(attempt 1 of 2)" in ray_server.log()


def test_an_actor_killed_on_the_retry_too_is_a_clear_500(ray_server):
    ray_server.wait_workers(1, timeout_s=300)
    with concurrent.futures.ThreadPoolExecutor(1) as threads:
        heavy = threads.submit(_post, ray_server, SLOW, deadline_s=60)
        first = _solving_actor()
        os.kill(first, signal.SIGKILL)
        second = _solving_actor(other_than=first, timeout_s=400)
        os.kill(second, signal.SIGKILL)
        answer = _answer(ray_server, heavy.result(600))

    assert answer.status_code == 500, answer.text[:2000]
    assert answer.headers["content-type"] == "application/problem+json"
    problem = answer.json()
    assert problem["title"] == "Solver worker died"
    assert "retried" in problem["detail"] and "again" in problem["detail"]
    assert "Traceback" not in answer.text
    # Ray restarts the actor once more; the next plan is served.
    ray_server.wait_workers(1)
    assert _answer(ray_server, _post(ray_server, LIGHT, deadline_s=30)).status_code in (200, 201)


def test_a_plan_past_its_deadline_is_504_and_its_actor_replaced(ray_server):
    before = _restarts(ray_server, "deadline")
    # Grace is 0 on this server. Its shape is built first, with time to spare, so the
    # short plan has no build to be allowed for. A plain plan cannot be made to overrun:
    # every solve stops at the deadline plus 0.5 s, and on a quiet machine the 400-node
    # plan was 201 in 0.42 s; nor a Monte Carlo, which a plan leaves out when its deadline
    # cannot hold it. A risk-bounded round solves at least 1 s (MIN_ROUND_BUDGET_S), past
    # the shortest deadline (0.5 s) and its kill, as in tests/server/pool/test_service_faults.py.
    built = _answer(ray_server, _post(ray_server, HEAVY, deadline_s=60))
    assert built.status_code in (200, 201), built.text[:2000]
    bounded = HEAVY | {"safety": {"max_ground_contact_probability": 0.01}}
    answer = _answer(ray_server, _post(ray_server, bounded, deadline_s=0.5))
    assert answer.status_code == 504, answer.text[:2000]
    problem = answer.json()
    assert problem["title"] == "Deadline exceeded"
    assert "deadline_s" in problem["detail"]
    assert _restarts(ray_server, "deadline") == before + 1
    readiness = ray_server.wait_workers(1)
    assert sum(w["restarts"] for w in readiness["workers"]) >= 1
    assert _answer(ray_server, _post(ray_server, LIGHT, deadline_s=30)).status_code in (200, 201)


def test_every_actor_busy_and_no_queue_is_503_with_retry_after(ray_server):
    ray_server.wait_workers(1)
    assert _post(ray_server, SLOW, wait="false", deadline_s=60).status_code == 202
    give_up = time.monotonic() + 60
    while time.monotonic() < give_up:
        states = [w["state"] for w in ray_server.readiness()["workers"]]
        if states == ["busy"]:
            break
        time.sleep(0.05)
    assert states == ["busy"], states
    refused = _post(ray_server, LIGHT)
    assert refused.status_code == 503, refused.text[:2000]
    assert int(refused.headers["retry-after"]) >= 1
    assert refused.json()["title"] == "Planner busy"


def test_the_ray_pool_without_ray_installed_says_what_to_install(tmp_path):
    # This interpreter has Ray; hide it from the service as an install without the extra.
    hide = "import sys; sys.modules['ray'] = None; from firedrop.cli import main; "
    done = subprocess.run(
        [sys.executable, "-c", hide + "sys.exit(main(['serve', '--port', '1']))"],
        cwd=REPO,
        env={**os.environ, "FIREDROP_POOL": "ray", "FIREDROP_DATA_DIR": str(tmp_path)},
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2, done.stderr
    assert "pip install 'firedrop[ray]'" in done.stderr
    assert "Traceback" not in done.stderr


def test_a_service_without_the_clusters_token_says_it_cannot_join(ray_cluster, make_server):
    # The cluster runs with token authentication; this service holds another token.
    env = {
        "FIREDROP_POOL": "ray",
        "FIREDROP_RAY_ADDRESS": ray_cluster.address,
        "RAY_AUTH_TOKEN": "0" * 64,
    }
    server = make_server(env=env, log_name="no-token.log").start()
    server.wait_healthy()
    give_up, readiness = time.monotonic() + 120, server.readiness()
    while "cannot join" not in readiness["detail"] and time.monotonic() < give_up:
        time.sleep(0.5)
        readiness = server.readiness()
    assert readiness["workers_ready"] == 0, readiness
    assert (
        f"cannot join the Ray cluster at FIREDROP_RAY_ADDRESS={ray_cluster.address}"
        in (readiness["detail"])
    ), readiness
    assert "token" in readiness["detail"].lower()
    refused = _post(server, LIGHT)
    assert refused.status_code == 503, refused.text
    assert "Traceback" not in refused.text and "Traceback" not in server.log()
