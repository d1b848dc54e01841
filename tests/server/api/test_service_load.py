"""Load: 32 concurrent clients, 500 requests. Only 201, 202 or 503-with-Retry-After come
back, and every plan the service accepted can be read back afterwards."""

from __future__ import annotations

import itertools
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import httpx
from service_harness import API_KEY, small_request

CLIENTS = 32
REQUESTS = 500


def test_32_clients_500_requests(service):
    tickets = itertools.count()
    lock = threading.Lock()
    answers: list[tuple[int, dict, dict]] = []

    def client(index: int) -> None:
        with httpx.Client(
            base_url=service.url, headers={"X-API-Key": API_KEY}, timeout=120
        ) as http:
            while True:
                with lock:
                    ticket = next(tickets)
                if ticket >= REQUESTS:
                    return
                # One request in five does not wait: it is polled afterwards.
                params = {"wait": "false"} if ticket % 5 == 0 else {}
                wind = {"speed_mps": (ticket % 7) * 0.5, "from_bearing_deg": 90.0}
                body = small_request(environment={"wind": wind})
                response = http.post("/v1/plans", json=body, params=params)
                try:
                    payload = response.json()
                except ValueError:
                    payload = {"text": response.text}
                with lock:
                    answers.append((response.status_code, dict(response.headers), payload))
                if response.status_code == 503:
                    # A client that honours Retry-After, a little impatiently.
                    time.sleep(min(float(response.headers.get("retry-after", 1)), 0.5))

    with ThreadPoolExecutor(CLIENTS) as pool:
        list(pool.map(client, range(CLIENTS)))

    assert len(answers) == REQUESTS
    statuses = {status for status, _, _ in answers}
    assert statuses <= {201, 202, 503}, [a for a in answers if a[0] not in (201, 202, 503)][:3]
    for status, headers, payload in answers:
        if status == 503:
            assert int(headers["retry-after"]) >= 1
            assert headers["content-type"] == "application/problem+json"
            assert payload["title"] == "Planner busy"
    accepted = [payload["id"] for status, _, payload in answers if status in (201, 202)]
    assert len(accepted) >= 20, "the service should have planned a good share of them"

    # Every accepted plan is there (the async ones once they are done).
    with httpx.Client(base_url=service.url, timeout=60) as http:
        for plan_id in accepted:
            give_up = time.monotonic() + 120
            while True:
                response = http.get(f"/v1/plans/{plan_id}")
                if response.status_code != 202 or time.monotonic() > give_up:
                    break
                time.sleep(0.1)
            assert response.status_code == 200, response.text
            assert response.json()["id"] == plan_id
    metrics = httpx.get(service.url + "/metrics").text
    rejected = sum(1 for status, _, _ in answers if status == 503)
    counted = next(
        float(line.split()[1])
        for line in metrics.splitlines()
        if line.startswith("firedrop_queue_rejections_total")
    )
    assert counted >= rejected
