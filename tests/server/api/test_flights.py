"""``/v1/plans/{plan_id}/flights`` on the shared service: a report posted, listed newest
first and read back whole; behind the key; refused whole (422 naming the field, 404 for a
plan not stored) with nothing stored; gone with its plan.
"""

from __future__ import annotations

import httpx
import pytest
from service_harness import small_request

from schemas import MAX_FLOWN_SAMPLES, FlightReport


@pytest.fixture(scope="module")
def plan_id(service) -> str:
    response = service.post_plan(small_request())
    assert response.status_code == 201, response.text
    return response.json()["id"]


def report(plan_id: str | None, samples: int = 3, miss: float = 0.2) -> dict:
    example = FlightReport.model_json_schema()["examples"][0]
    flown = [
        {"t_s": 0.1 * i, "position_m": [-40.0 + i, 0.0, 25.0], "velocity_mps": [10.0, 0.0, 0.0]}
        for i in range(samples)
    ]
    release = {**example["release"], "predicted_miss_m": miss}
    return {**example, "plan_id": plan_id, "flown": flown, "release": release}


def test_a_report_is_stored_listed_newest_first_and_read_back(http, plan_id):
    first = http.post(f"/v1/plans/{plan_id}/flights", json=report(plan_id, miss=0.3))
    second = http.post(f"/v1/plans/{plan_id}/flights", json=report(None, samples=5))
    assert first.status_code == second.status_code == 201, first.text
    stored = second.json()
    assert second.headers["location"] == f"/v1/plans/{plan_id}/flights/{stored['id']}"
    assert stored["plan_id"] == plan_id and stored["flown_samples"] == 5
    listed = http.get(f"/v1/plans/{plan_id}/flights").json()["items"]
    ids = [item["id"] for item in listed]
    assert ids[:2] == [stored["id"], first.json()["id"]]
    assert listed[1]["predicted_miss_m"] == 0.3 and listed[1]["outcome"] == "flown"
    one = http.get(second.headers["location"])
    assert one.status_code == 200
    flight = one.json()
    assert flight["id"] == stored["id"] and flight["created_at"] == stored["created_at"]
    assert FlightReport.model_validate(flight["report"]) == FlightReport.model_validate(
        report(None, samples=5)
    )
    page = http.get(f"/v1/plans/{plan_id}/flights", params={"limit": 1}).json()
    older = http.get(
        f"/v1/plans/{plan_id}/flights", params={"limit": 1, "cursor": page["next_cursor"]}
    ).json()
    assert [page["items"][0]["id"], older["items"][0]["id"]] == ids[:2]


def test_bad_reports_are_refused_whole_and_store_nothing(service, http, plan_id):
    path = f"/v1/plans/{plan_id}/flights"
    before = len(http.get(path, params={"limit": 100}).json()["items"])
    anonymous = httpx.post(service.url + path, json=report(plan_id), timeout=30)
    assert anonymous.status_code == 401
    too_long = http.post(path, json=report(plan_id, samples=MAX_FLOWN_SAMPLES + 1))
    assert too_long.status_code == 422
    assert too_long.json()["errors"][0]["loc"] == "flown"
    assert str(MAX_FLOWN_SAMPLES) in too_long.json()["errors"][0]["message"]
    bad_field = http.post(path, json={**report(plan_id), "outcome": "crashed"})
    assert bad_field.status_code == 422 and bad_field.json()["errors"][0]["loc"] == "outcome"
    other = http.post(path, json=report("0" * 32))
    assert other.status_code == 422 and other.json()["errors"][0]["loc"] == "plan_id"
    assert len(http.get(path, params={"limit": 100}).json()["items"]) == before
    unknown = http.post("/v1/plans/nosuchplan/flights", json=report(None))
    assert unknown.status_code == 404 and unknown.json()["type"].endswith("plan-not-found")
    assert http.get("/v1/plans/nosuchplan/flights").status_code == 404
    assert http.get(f"{path}/nosuchflight").status_code == 404


def test_deleting_the_plan_deletes_its_flights(service, http):
    plan = service.post_plan(small_request()).json()["id"]
    posted = http.post(f"/v1/plans/{plan}/flights", json=report(plan))
    assert posted.status_code == 201
    assert http.delete(f"/v1/plans/{plan}").status_code == 204
    assert http.get(posted.headers["location"]).status_code == 404
    assert http.get(f"/v1/plans/{plan}/flights").status_code == 404
