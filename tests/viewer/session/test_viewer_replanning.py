"""Background re-planning (viewer.session.replanning): what changed, and the debounced worker."""

import threading
import time

import schemas
from viewer.session.replanning import LatestJobWorker, change_kind, replan_request

BASE = schemas.PlanRequest(payload=schemas.Payload(mass_kg=0.85))


def with_wind(request, speed, bearing=0.0):
    wind = schemas.Wind(speed_mps=speed, from_bearing_deg=bearing)
    return request.model_copy(
        update={"environment": request.environment.model_copy(update={"wind": wind})}
    )


def test_change_kind():
    assert change_kind(None, BASE) == "full"
    assert change_kind(BASE, BASE.model_copy()) == "none"
    assert change_kind(BASE, with_wind(BASE, 3.0, 135.0)) == "wind"
    heavier = BASE.model_copy(update={"payload": schemas.Payload(mass_kg=1.0)})
    assert change_kind(BASE, heavier) == "full"
    assert change_kind(BASE, with_wind(heavier, 3.0)) == "full"
    sloped = BASE.model_copy(
        update={"environment": schemas.Environment(terrain=schemas.Terrain(grade_percent=20))}
    )
    assert change_kind(BASE, sloped) == "full"


def test_replan_starts_from_the_plans_entry_with_the_new_wind(plan):
    wind = schemas.Wind(speed_mps=4.0, from_bearing_deg=90.0)
    request = replan_request(plan, wind)
    assert request.state.position_m == plan.entry.position_m
    assert request.state.velocity_mps == plan.entry.velocity_mps
    assert request.state.pitch_rad == plan.entry.pitch_rad
    assert request.wind == wind
    assert request.risk.samples == 0, "the service's default for a re-plan: no Monte Carlo"


def test_a_replan_carries_the_risk_it_is_given(plan):
    risk = schemas.RiskSettings(samples=200, seed=7, sample_flights=4)
    request = replan_request(plan, schemas.Wind(speed_mps=2.0, from_bearing_deg=0.0), risk)
    assert request.risk == risk


def test_a_burst_of_changes_runs_once_with_the_newest():
    ran = []
    worker = LatestJobWorker(ran.append)
    try:
        for k in range(25):
            worker.submit(k, delay_s=0.2)
            time.sleep(0.005)
        assert worker.wait_idle(timeout_s=5.0)
        assert ran == [24]
    finally:
        worker.close()


def test_changes_during_a_run_wait_and_only_the_newest_follows():
    started, release = threading.Event(), threading.Event()
    ran = []

    def handler(job):
        ran.append(job)
        if job == "first":
            started.set()
            release.wait(5.0)

    worker = LatestJobWorker(handler)
    try:
        worker.submit("first")
        assert started.wait(5.0)
        for k in range(10):
            worker.submit(k, delay_s=0.0)
        release.set()
        assert worker.wait_idle(timeout_s=5.0)
        assert ran == ["first", 9]  # never two at once, never a backlog
    finally:
        worker.close()


def test_a_failing_job_does_not_stop_the_worker():
    ran = []

    def handler(job):
        if job == "bad":
            raise RuntimeError("the service fell over")
        ran.append(job)

    worker = LatestJobWorker(handler)
    try:
        worker.submit("bad")
        assert worker.wait_idle(timeout_s=5.0)
        worker.submit("good")
        assert worker.wait_idle(timeout_s=5.0)
        assert ran == ["good"]
    finally:
        worker.close()


def test_cancel_drops_a_waiting_job():
    ran = []
    worker = LatestJobWorker(ran.append)
    try:
        worker.submit("late", delay_s=0.3)
        worker.cancel()
        time.sleep(0.5)
        assert ran == []
    finally:
        worker.close()
