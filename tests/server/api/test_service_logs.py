"""The service's log: one ``key=value`` format for firedrop and uvicorn, lines that say why.

A real ``firedrop serve``: every line of its log must parse as
``ts level logger msg`` fields; a plan's access line carries the plan id,
status and solve time, a 4xx line the reason; the ready banner comes once,
after the worker is ready.
"""

from __future__ import annotations

import re
import signal

import httpx
from service_harness import small_request

from schemas.service.logs import parse_line

HEAD = re.compile(
    r"^ts=\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z "
    r"level=(debug|info|warning|error|critical) logger=[\w.]+ msg="
)


def test_every_line_is_one_format_and_says_what_happened(make_server):
    server = make_server(env={"FIREDROP_LOG_LEVEL": "info"}).start()
    server.wait_ready()
    plan = httpx.post(server.url + "/v1/plans", json=small_request(), timeout=120).json()
    bad = httpx.post(server.url + "/v1/plans", json={"payload": {"mass_kg": -1}}, timeout=10)
    missing = httpx.get(server.url + "/v1/plans/no-such-plan", timeout=10)
    assert (bad.status_code, missing.status_code) == (422, 404)
    assert server.stop(signal.SIGINT) == 0

    lines = [line for line in server.log().splitlines() if line.strip()]
    odd = [line for line in lines if not HEAD.match(line)]
    assert odd == [], "lines in another format:\n" + "\n".join(odd)
    records = [parse_line(line) for line in lines]
    loggers = {r["logger"] for r in records}
    assert {"uvicorn.error", "firedrop.server", "firedrop.access"} <= loggers

    access = [r for r in records if r["logger"] == "firedrop.access"]
    made = next(r for r in access if r["method"] == "POST" and r["status"] == "201")
    assert made["plan_id"] == plan["id"] and made["plan_status"] == plan["status"] == "optimal"
    assert float(made["solve_ms"]) == round(plan["timings"]["solve_ms"], 3)
    refused = next(r for r in access if r["status"] == "422")
    assert refused["level"] == "warning"
    assert refused["reason"] == "payload.mass_kg: " + bad.json()["errors"][0]["message"]
    lost = next(r for r in access if r["status"] == "404")
    assert lost["reason"] == missing.json()["detail"]
    assert not any(r["path"] in ("/healthz", "/readyz") for r in access)  # probes: debug only

    ready = [i for i, r in enumerate(records) if r["msg"].startswith("firedrop service ready")]
    worker = next(i for i, r in enumerate(records) if "ready in" in r["msg"])
    assert len(ready) == 1 and ready[0] > worker
    assert records[ready[0]]["url"] == server.url
