"""A flight's report goes back to the service: ``firedrop fly PLAN_ID`` flies a stored plan
against the simulated vehicle and posts its report to the shared service, where it is read
back whole, its flown track the simulator's own track (its ground truth) within a tolerance.
"""

from __future__ import annotations

import json

import numpy as np
from flying import SimVehicle
from service_harness import API_KEY

from firedrop.cli import main
from schemas import FLOWN_HZ, FlightReport

POSITION_TOLERANCE_M = 0.3
"""How far a flown sample may lie from the simulator's track: LOCAL_POSITION_NED is its state
at 50 Hz, so this is what lies between two of its samples at the dive's 15 m/s and the
rounding, not a noise model."""

VELOCITY_TOLERANCE_MPS = 0.8

FLIGHT_REQUEST = {"payload": {"mass_kg": 0.85}, "target": {"lat_deg": 47.0, "lon_deg": 8.0}}
"""tests/flight/conftest.py's paper drop, written here: ``from conftest import`` finds
whichever conftest module was imported first (tests/planner's, in a whole run)."""


def sim_track_enu(vehicle: SimVehicle, target_ned: list[float]) -> tuple[np.ndarray, np.ndarray]:
    """The simulator's logged positions and velocities, ENU about the target."""
    rows = np.array([row[1:7] for row in vehicle.log["track"]], dtype=float)
    ned = rows[:, 0:3] - np.asarray(target_ned)
    to_enu = np.array([1, 0, 2]), np.array([1.0, 1.0, -1.0])
    return ned[:, [1, 0, 2]] * to_enu[1], rows[:, 3:6][:, [1, 0, 2]] * to_enu[1]


def test_a_stored_plan_flown_posts_its_report_and_the_flown_track_is_the_vehicles(
    client, service, tmp_path, capsys
):
    plan = client.plan(FLIGHT_REQUEST, deadline_s=10.0).model_dump(mode="json")
    assert plan["status"] == "optimal", plan.get("reason")
    with SimVehicle(plan, "px4", tmp_path) as vehicle:
        args = ["fly", plan["id"], "--server", service.url, "--api-key", API_KEY]
        args += ["--connect", vehicle.url, "--stack", "px4", "--hold-s", "0.5"]
        args += ["--replan-hz", "0", "--report", str(tmp_path / "report.json")]
        assert main(args) == 0
        vehicle.stop()
    assert "report posted ->" in capsys.readouterr().err
    listed = client.list_flights(plan["id"]).items
    assert len(listed) == 1 and listed[0].outcome == "flown"
    stored = client.get_flight(plan["id"], listed[0].id).report
    kept = json.loads((tmp_path / "report.json").read_text())
    del kept["track"], kept["track_columns"]
    assert stored == FlightReport.model_validate_json(json.dumps(kept))
    # The flown track: 10 Hz from the start of the dive to the hand-back.
    t = np.array([s.t_s for s in stored.flown])
    assert stored.flown_hz == FLOWN_HZ and np.all(np.diff(t) > 0.09)
    assert np.median(np.diff(t)) < 0.11 and t[-1] > plan["trajectory"][-1]["t_s"]
    start = np.array(plan["trajectory"][0]["position_m"])
    assert np.linalg.norm(np.array(stored.flown[0].position_m) - start) < 3.0
    # Each sample lies on the simulator's own track, moving as it did there.
    positions, velocities = sim_track_enu(vehicle, stored.target_ned_m)
    gaps, speed_gaps = [], []
    for sample in stored.flown:
        distance = np.linalg.norm(positions - np.array(sample.position_m), axis=1)
        nearest = int(np.argmin(distance))
        gaps.append(distance[nearest])
        speed_gaps.append(np.linalg.norm(velocities[nearest] - np.array(sample.velocity_mps)))
    assert max(gaps) < POSITION_TOLERANCE_M and max(speed_gaps) < VELOCITY_TOLERANCE_MPS
    # The predicted landing is where the simulated payload landed.
    landing = np.array(vehicle.log["payload"]["landing_ned"]) - np.array(stored.target_ned_m)
    predicted = np.array(stored.release.predicted_landing_m)
    landing_gap = float(np.hypot(landing[1] - predicted[0], landing[0] - predicted[1]))
    assert landing_gap < 1.0
    print(
        f"flown: {len(t)} samples over {t[-1]:.1f} s; off the simulator's track at most "
        f"{max(gaps):.3f} m, {max(speed_gaps):.3f} m/s; predicted landing {landing_gap:.3f} m "
        f"from the simulated one; report {len(stored.model_dump_json())} bytes"
    )


def test_a_failed_post_says_so_and_keeps_the_report(tmp_path, capsys, monkeypatch):
    from argparse import Namespace

    from firedrop.fly import post_report
    from flight.executor.report import FlightReport as ExecutorReport

    report = ExecutorReport("p1", "px4", "udpout:127.0.0.1:14540", outcome="flown")
    path = tmp_path / "kept.json"
    report.write(path)
    args = Namespace(server="http://127.0.0.1:9", report=path, api_key=None)
    assert not post_report(report, args)
    err = capsys.readouterr().err
    assert "the report was not posted to http://127.0.0.1:9" in err and str(path) in err
    assert json.loads(path.read_text())["plan_id"] == "p1"
    monkeypatch.chdir(tmp_path)  # without --report: a file of its own, here
    assert not post_report(report, Namespace(server="http://127.0.0.1:9", report=None))
    kept = list(tmp_path.glob("firedrop-flight-p1-*.json"))
    assert len(kept) == 1 and str(kept[0].name) in capsys.readouterr().err


def test_a_long_flight_is_thinned_to_what_the_service_takes():
    from flight.executor.report import FlightReport as ExecutorReport
    from schemas import MAX_FLOWN_SAMPLES

    report = ExecutorReport("p1", "px4", "udpout:127.0.0.1:14540", outcome="flown")
    for k in range(3 * MAX_FLOWN_SAMPLES + 7):
        assert report.add_flown(k / FLOWN_HZ, [k, 0, 25], [10, 0, 0])
    assert not report.add_flown((k + 0.5) / FLOWN_HZ, [0, 0, 0], [0, 0, 0])  # within a tick
    posted = FlightReport.model_validate_json(json.dumps(report.posted()))
    assert len(posted.flown) <= MAX_FLOWN_SAMPLES and posted.flown_hz == FLOWN_HZ / 4
    assert "track" not in report.posted() and report.to_dict()["track"] == []
