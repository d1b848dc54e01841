"""A flight's report goes back to the service: ``firedrop fly PLAN_ID`` flies a stored plan
against the simulated vehicle and posts its report to the shared service, where it is read
back whole, its flown track the simulator's own track (its ground truth) within a tolerance.
"""

from __future__ import annotations

import json

import numpy as np
from conftest import PAPER_REQUEST
from flying import SimVehicle
from service_harness import API_KEY

from firedrop.cli import main
from schemas import FLOWN_HZ, FlightReport

POSITION_TOLERANCE_M = 0.3
"""How far a flown sample may lie from the simulator's track: LOCAL_POSITION_NED is its state
at 50 Hz, so this is what lies between two of its samples at the dive's 15 m/s and the
rounding, not a noise model."""

VELOCITY_TOLERANCE_MPS = 0.8


def sim_track_enu(vehicle: SimVehicle, target_ned: list[float]) -> tuple[np.ndarray, np.ndarray]:
    """The simulator's logged positions and velocities, ENU about the target."""
    rows = np.array([row[1:7] for row in vehicle.log["track"]], dtype=float)
    ned = rows[:, 0:3] - np.asarray(target_ned)
    to_enu = np.array([1, 0, 2]), np.array([1.0, 1.0, -1.0])
    return ned[:, [1, 0, 2]] * to_enu[1], rows[:, 3:6][:, [1, 0, 2]] * to_enu[1]


def test_a_stored_plan_flown_posts_its_report_and_the_flown_track_is_the_vehicles(
    client, service, tmp_path, capsys
):
    plan = client.plan(PAPER_REQUEST, deadline_s=10.0).model_dump(mode="json")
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
