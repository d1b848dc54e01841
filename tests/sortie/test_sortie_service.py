"""A sortie on the real service (the shared server): one job, its drops real plans that
pass the single plan's re-flight, a timeline that adds up, a rate that matches it, each
vehicle's mission, and bad input refused by name."""

from __future__ import annotations

import json
import math
import time

import pytest
from sortie_cases import fire_line_request, local, lonlat

pytestmark = pytest.mark.slow


def _planned(http, body: dict, timeout_s: float = 240.0) -> dict:
    answer = http.post("/v1/sorties", json=body, params={"deadline_s": 8})
    assert answer.status_code == 202, answer.text
    location = answer.headers["Location"]
    assert answer.json()["drops_total"] == 3
    give_up = time.monotonic() + timeout_s
    while time.monotonic() < give_up:
        polled = http.get(location)
        if polled.status_code == 200:
            return polled.json()
        assert polled.status_code == 202, polled.text
        time.sleep(0.5)
    raise AssertionError("the sortie was not planned in time")


@pytest.fixture(scope="module")
def planned(service):
    import httpx
    from service_harness import API_KEY

    with httpx.Client(base_url=service.url, headers={"X-API-Key": API_KEY}, timeout=60) as http:
        sortie = _planned(http, fire_line_request())
        plans = {
            d["plan_id"]: http.get(f"/v1/plans/{d['plan_id']}").json() for d in sortie["drops"]
        }
    return sortie, plans


def test_every_drop_is_a_stored_plan_that_passes_the_reflight(planned):
    sortie, plans = planned
    assert sortie["status"] == "complete"
    assert {d["vehicle"] for d in sortie["drops"]} == {"alpha", "bravo"}
    for drop in sortie["drops"]:
        plan = plans[drop["plan_id"]]
        assert plan["id"] == drop["plan_id"] and plan["status"] == "optimal"
        check = plan["verification"]
        assert check["miss_distance_m"] < 0.5
        assert check["min_clearance_m"] > 0.0 and check["max_state_error_m"] < 1.0
        assert plan["request"]["target"]["lat_deg"] == pytest.approx(drop["target"]["lat_deg"])


def test_a_drop_plans_and_reflies_as_the_same_request_alone(planned, http):
    """The same request posted as a single plan: the same re-flight's figures."""
    sortie, plans = planned
    drop_plan = plans[sortie["drops"][0]["plan_id"]]
    alone = http.post("/v1/plans", json=drop_plan["request"], params={"deadline_s": 8})
    assert alone.status_code == 201, alone.text
    single = alone.json()
    assert single["status"] == drop_plan["status"]
    for figure in ("miss_distance_m", "min_clearance_m"):
        assert single["verification"][figure] == pytest.approx(
            drop_plan["verification"][figure], abs=0.05
        )


def test_the_timeline_adds_up_and_the_rate_matches_it(planned):
    sortie, plans = planned
    by_index = {d["index"]: d for d in sortie["drops"]}
    base = local(*reversed(lonlat(150.0, -400.0)))
    for timeline in sortie["timeline"]:
        t = 0.0
        events = timeline["events"]
        assert [e["t_s"] for e in events] == sorted(e["t_s"] for e in events)
        for event in events:
            drop = by_index[event["drop"]]
            plan = plans[drop["plan_id"]]
            target = local(drop["target"]["lat_deg"], drop["target"]["lon_deg"])
            start = [target[i] + plan["trajectory"][0]["position_m"][i] for i in (0, 1)]
            end = [target[i] + plan["trajectory"][-1]["position_m"][i] for i in (0, 1)]
            expected = {
                "leave_base": t,
                "start_drop": t + math.dist(base, start) / 10.0,
                "release": None,
                "end_drop": None,
                "at_base": None,
                "refilled": None,
            }
            if event["event"] == "leave_base":
                t = event["t_s"]
                assert event["t_s"] == pytest.approx(expected["leave_base"], abs=0.01)
            elif event["event"] == "start_drop":
                assert event["t_s"] == pytest.approx(expected["start_drop"], abs=0.01)
                t = event["t_s"]
            elif event["event"] == "release":
                assert event["t_s"] == pytest.approx(t + plan["release"]["time_s"], abs=0.01)
            elif event["event"] == "end_drop":
                t = t + plan["trajectory"][-1]["t_s"]
                assert event["t_s"] == pytest.approx(t, abs=0.01)
            elif event["event"] == "at_base":
                t = t + math.dist(base, end) / 10.0
                assert event["t_s"] == pytest.approx(t, abs=0.01)
            else:
                t += 45.0
                assert event["t_s"] == pytest.approx(t, abs=0.01)
        assert timeline["end_s"] == pytest.approx(t, abs=0.01)
    duration = max(tl["end_s"] for tl in sortie["timeline"])
    assert sortie["duration_s"] == pytest.approx(duration)
    assert sortie["covered_m"] == pytest.approx(299.5, abs=0.5)
    assert sortie["rate_m_per_h"] == pytest.approx(sortie["covered_m"] / duration * 3600.0)
    exposure = sum(p["exposure"]["time_in_zone_s"] for p in plans.values())
    assert sortie["exposure_s"] == pytest.approx(exposure)
    assert sortie["limits"]["limiting"] in ("transit", "refill", "manoeuvre", "endurance")


def test_each_vehicle_has_its_whole_sortie_as_a_mission(planned, http):
    sortie, _ = planned
    for vehicle in ("alpha", "bravo"):
        trips = sum(1 for d in sortie["drops"] if d["vehicle"] == vehicle)
        qgc = http.get(f"/v1/sorties/{sortie['id']}/mission", params={"vehicle": vehicle})
        assert qgc.status_code == 200, qgc.text
        items = json.loads(qgc.text)["mission"]["items"]
        assert sum(1 for i in items if i["command"] == 211) == trips  # DO_GRIPPER per drop
        assert sum(1 for i in items if i["command"] == 21) == trips  # a landing per trip
        waypoints = http.get(
            f"/v1/sorties/{sortie['id']}/mission",
            params={"vehicle": vehicle, "format": "ardupilot_waypoints"},
        )
        assert waypoints.text.startswith("QGC WPL 110")


@pytest.mark.parametrize(
    "overrides, loc",
    [
        (
            {"fire_line": {"type": "LineString", "coordinates": [lonlat(0, 0)]}},
            "fire_line.coordinates",
        ),
        (
            {
                "fire_line": {
                    "type": "Polygon",
                    "coordinates": [
                        [
                            lonlat(0, 0),
                            lonlat(100, 100),
                            lonlat(100, 0),
                            lonlat(0, 100),
                            lonlat(0, 0),
                        ]
                    ],
                }
            },
            "fire_line.coordinates",
        ),
        (
            {
                "spacing_m": 1.0,
                "fire_line": {"type": "LineString", "coordinates": [lonlat(0, 0), lonlat(900, 0)]},
            },
            "spacing_m",
        ),
    ],
)
def test_bad_input_is_a_422_naming_the_field(http, overrides, loc):
    answer = http.post("/v1/sorties", json=fire_line_request(**overrides))
    assert answer.status_code == 422, answer.text
    errors = answer.json()["errors"]
    assert errors[0]["loc"] == loc and errors[0]["message"]


def test_a_base_too_far_names_the_endurance_and_the_trip(http):
    body = fire_line_request()
    for vehicle in body["vehicles"]:
        vehicle["endurance_s"] = 60.0
    answer = http.post("/v1/sorties", json=body)
    assert answer.status_code == 422
    error = answer.json()["errors"][0]
    assert error["loc"] == "vehicles" and error["value"] == 60 and error["limit"] > 60


def test_an_unknown_sortie_is_404(http):
    assert http.get("/v1/sorties/nosuchsortie").status_code == 404
