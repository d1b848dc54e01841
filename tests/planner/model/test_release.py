"""Release models: mass curves as in Fig. 4, and eq. 11 itself."""

import math

import numpy as np
import pytest
from planning_model import PLANNING_TRUTH

from planner.model.release import BucketRelease, bucket_drain_time_s, bucket_outflow_kg_per_s
from planner.report.trajectory import dense

G = 9.80665
HEADING_NORTH = {"heading_deg": 0.0}


def _release_samples(planner, release):
    result = planner.plan(
        {
            "payload": {"mass_kg": 0.85, "release": release},
            "constraints": HEADING_NORTH,
            "truth_model": PLANNING_TRUTH,  # re-flown in the plan's own model
        }
    )
    plan = result.to_dict()
    plan["_manoeuvre"] = result.manoeuvre
    assert plan["status"] == "optimal", plan["reason"]
    stage = next(s for s in plan["stages"] if s["name"] == "release")
    samples = [s for s in plan["trajectory"] if stage["start_s"] <= s["t_s"] <= stage["end_s"]]
    t = np.array([s["t_s"] for s in samples])
    m = np.array([s["mass_kg"] for s in samples])
    return plan, stage, t, m


def _mass_at(plan, t):
    """The planned mass at any time (the dense plan, not the samples)."""
    return float(dense(plan["_manoeuvre"]).at([t])[1][0])


def test_pump_mass_falls_linearly_and_empties_at_the_stage_end(planner):
    plan, stage, t, m = _release_samples(planner, {"model": "pump", "flow_kg_per_s": 2.0})
    assert stage["end_s"] - stage["start_s"] == pytest.approx(0.85 / 2.0)  # tau_rel = m / flow
    slope, intercept = np.polyfit(t, m, 1)
    assert slope == pytest.approx(-2.0, rel=1e-6)
    assert np.max(np.abs(m - (slope * t + intercept))) < 1e-9
    assert _mass_at(plan, stage["start_s"]) == pytest.approx(3.87)
    assert _mass_at(plan, stage["end_s"] - 1e-9) == pytest.approx(3.02, abs=1e-8)


def test_bucket_outflow_slows_as_it_empties_and_ends_empty(planner):
    plan, stage, t, m = _release_samples(planner, {"model": "bucket"})
    assert _mass_at(plan, stage["start_s"]) == pytest.approx(3.87)
    assert _mass_at(plan, stage["end_s"] - 1e-9) == pytest.approx(3.02, abs=1e-6)
    rate = -np.diff(m) / np.diff(t)
    assert np.all(rate > 0)
    # The Torricelli outflow weakens with the head of fluid: the curve flattens
    # towards the end, unlike the pump's straight line.
    assert rate[-1] < 0.5 * rate[0]


def test_bucket_drains_slower_while_falling():
    bucket = BucketRelease()
    hover = bucket_outflow_kg_per_s(0.85, G, bucket)
    falling = bucket_outflow_kg_per_s(0.85, 0.5 * G, bucket)  # dv_z/dt = -g/2
    assert falling == pytest.approx(hover / math.sqrt(2.0))  # eq. 11: rate ~ sqrt(g + dv_z/dt)
    assert bucket_outflow_kg_per_s(0.85, -1.0, bucket) == 0.0  # faster than free fall: no flow
    assert bucket_drain_time_s(0.85, 0.5 * G, bucket) > bucket_drain_time_s(0.85, G, bucket)


def test_eq11_by_hand():
    # a_hole 1.3e-3 m2, a_bucket 0.01 m2, water, 0.85 kg: head h = m / (rho a) = 8.5 cm.
    bucket = BucketRelease()
    head = 0.85 / (1000.0 * 0.01)
    exit_speed = math.sqrt(2 * G * head)  # eq. 10
    assert bucket_outflow_kg_per_s(0.85, G, bucket) == pytest.approx(1.3e-3 * 1000.0 * exit_speed)
    # Under constant g the bucket empties in 2 sqrt(m0) / c, c = a_hole sqrt(2 g rho / a_bucket).
    c = 1.3e-3 * math.sqrt(2 * G * 1000.0 / 0.01)
    assert bucket_drain_time_s(0.85, G, bucket) == pytest.approx(2 * math.sqrt(0.85) / c)


def test_bucket_release_time_follows_the_felt_gravity(planner):
    plan, stage, t, m = _release_samples(planner, {"model": "bucket"})
    duration = stage["end_s"] - stage["start_s"]
    samples = [s for s in plan["trajectory"] if stage["start_s"] <= s["t_s"] <= stage["end_s"]]
    vz = np.array([s["velocity_mps"][2] for s in samples])
    mean_accel = (vz[-1] - vz[0]) / (t[-1] - t[0])
    hover_drain = bucket_drain_time_s(0.85, G, BucketRelease())
    # Pulling up (dv_z/dt > 0) drains faster than at hover; falling, slower.
    if mean_accel > 0:
        assert duration < hover_drain
    else:
        assert duration > hover_drain


def test_gradual_release_reports_its_footprint(planner):
    for aim in ("first", "centroid"):
        plan, stage, t, m = _release_samples(planner, {"model": "pump", "aim": aim})
        fp = plan["footprint"]
        assert fp["aim"] == aim
        assert fp["length_m"] > 0.5 and fp["spread_m"] > 0.1
        # Parcels land in order along the run (heading north: increasing y).
        ys = [p[1] for p in fp["parcels_m"]]
        assert all(b >= a for a, b in zip(ys, ys[1:], strict=False))
        aimed = fp["first_m"] if aim == "first" else fp["centroid_m"]
        assert math.hypot(aimed[0], aimed[1]) < 0.05  # the aimed point is on the target
        assert plan["verification"]["miss_distance_m"] < 0.5
        if aim == "centroid":
            assert plan["verification"]["centroid_miss_m"] < 0.5
