"""Issue 18 in the summary (viewer.text.safety): exposure, its ratio, failsafe, risk bound."""

from safe_plans import with_safety

import schemas
from viewer.text import summary
from viewer.text.safety import ratio_text, safety_rows


def test_the_exposure_and_the_conventional_drops_are_shown_with_their_ratio(plan):
    safe = with_safety(plan, plan_time_s=0.83, conventional_time_s=1.07)
    rows = dict(summary.summary_rows(safe))
    e, c = safe.exposure, safe.conventional.exposure
    assert rows["Exposure"] == (
        f"{e.time_in_zone_s:.2f} s inside, lowest {e.lowest_height_m:.1f} m over it, "
        f"peak {e.peak_speed_mps:.1f} m/s"
    )
    assert rows["Conventional drop"].startswith(f"{c.time_in_zone_s:.2f} s inside")
    ratio = c.time_in_zone_s / e.time_in_zone_s  # 1.29: the dive is shorter in the heat
    assert rows["Exposure ratio"].startswith(f"{ratio:.2f} (conventional / this plan)")
    assert "the dive spends less time" in rows["Exposure ratio"]


def test_a_ratio_below_one_says_the_conventional_drop_is_shorter(plan):
    text = ratio_text(with_safety(plan, plan_time_s=1.35, conventional_time_s=1.24))
    assert text.startswith(f"{1.24 / 1.35:.2f}") and "conventional drop spends less" in text


def test_without_a_conventional_drop_the_ratio_says_why(plan):
    safe = with_safety(plan).model_copy(
        update={"conventional": None, "exposure_ratio": None, "replanned_from": "p0"}
    )
    rows = dict(safety_rows(safe))
    assert rows["Exposure ratio"] == "- (no conventional drop to compare)"
    assert rows["Conventional drop"].startswith("not planned (a re-plan")


def test_a_conventional_drop_left_out_by_the_deadline_says_so(plan):
    reason = "no time left for the conventional drop; raise deadline_s"
    safe = with_safety(plan).model_copy(
        update={
            "conventional": None,
            "exposure_ratio": None,
            "omitted": [schemas.Omission(part="conventional", reason=reason)],
        }
    )
    assert dict(safety_rows(safe))["Conventional drop"] == f"left out: {reason}"


def test_the_fire_zone_says_where_its_radius_came_from(plan):
    assert "(default: footprint + 5 m)" in dict(safety_rows(with_safety(plan)))["Fire zone"]
    assert "radius 8.0 m (set)" in dict(safety_rows(with_safety(plan, radius_m=8.0)))["Fire zone"]


def test_the_failsafe_row_gives_the_re_flights_verdict(plan):
    survives = dict(safety_rows(with_safety(plan, survives=True)))["Stuck-payload failsafe"]
    assert survives.startswith("branch planned; survives")
    crashes = dict(safety_rows(with_safety(plan, survives=False)))["Stuck-payload failsafe"]
    assert "crashes" in crashes
    assert dict(safety_rows(with_safety(plan, failsafe=False)))[
        "Stuck-payload failsafe"
    ].startswith("off")


def test_the_risk_bound_row_reports_the_rounds(plan):
    safe = with_safety(plan, failsafe=False)
    request = safe.request.model_copy(
        update={"safety": schemas.Safety(max_ground_contact_probability=1e-3)}
    )
    rounds = [
        schemas.SafetyRound(
            clearance_backoff_m=b,
            thrust_reserve=t,
            cost=1.0,
            ground_contacts=c,
            samples=500,
            ground_contact_upper=u,
        )
        for b, t, c, u in ((0.0, 0.0, 5, 0.02), (1.5, 0.05, 0, 0.0006))
    ]
    report = schemas.SafetyReport(
        max_ground_contact_probability=1e-3,
        confidence=0.95,
        samples=500,
        met=True,
        rounds=rounds,
        reached=0.0006,
    )
    text = dict(safety_rows(safe.model_copy(update={"request": request, "safety": report})))
    assert text["Risk bound"].startswith("met: 0.06 % (95 % upper bound) against 0.001 after 2")
    assert "clearance +1.5 m, thrust reserve 5 %" in text["Risk bound"]
    assert dict(safety_rows(safe))["Risk bound"] == "off"
