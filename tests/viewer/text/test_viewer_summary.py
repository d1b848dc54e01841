"""The summary panel and the comparison (viewer.text.summary)."""

import math

from made_up_plans import make_plan

from viewer.text import summary


def test_summary_shows_heading_and_release_figures(plan):
    rows = dict(summary.summary_rows(plan))
    assert rows["Plan"] == plan.id
    assert rows["Heading"] == f"{plan.heading_deg:.1f}°"
    release = plan.release
    assert rows["Release height"].startswith(f"{release.height_above_terrain_m:.1f} m")
    assert rows["Release distance"].startswith(f"{release.horizontal_distance_m:.1f} m")
    speed = math.hypot(*release.velocity_mps[:2])
    assert rows["Release speed"].startswith(f"{speed:.1f} m/s")
    assert rows["Fall time"] == f"{release.fall_time_s:.2f} s"
    assert rows["Miss distance"].startswith(f"{plan.verification.miss_distance_m:.2f} m")
    assert rows["Min clearance"].startswith(f"{plan.verification.min_clearance_m:.1f} m")


def test_peak_speed_is_set_against_v_nd_as_a_gain(plan):
    text = dict(summary.summary_rows(plan))["Peak speed"]
    gain = plan.peak_horizontal_speed_mps / plan.envelope.loaded.v_nd_mps
    assert f"{plan.peak_horizontal_speed_mps:.1f} m/s" in text
    assert f"{gain:.2f} v_nd" in text
    assert f"{(gain - 1) * 100:+.0f} %" in text


def test_release_failure_verdict(plan):
    crash = dict(summary.summary_rows(plan))["Release failure"]
    assert "crash" in crash
    assert f"{plan.verification.release_failure.impact_speed_mps:.1f} m/s" in crash
    safe = dict(summary.summary_rows(make_plan(stuck_hits_terrain=False)))["Release failure"]
    assert safe.startswith("recovers")


def test_footprint_only_for_gradual_release(plan, pump_plan):
    assert "Footprint" not in dict(summary.summary_rows(plan))
    footprint = dict(summary.summary_rows(pump_plan))["Footprint"]
    assert f"spread {pump_plan.footprint.spread_m:.1f} m" in footprint


def test_markdown_is_a_table_with_the_envelope_note(plan):
    text = summary.summary_markdown(plan)
    assert text.startswith("| Figure | Value |")
    assert plan.envelope.note in text


def test_comparison_puts_two_plans_side_by_side(plan, pump_plan):
    text = summary.comparison_markdown(plan, pump_plan)
    assert f"A: {plan.id}" in text and f"B: {pump_plan.id}" in text
    heading_row = next(line for line in text.splitlines() if line.startswith("| Heading "))
    assert f"{plan.heading_deg:.1f}°" in heading_row
    assert f"{pump_plan.heading_deg:.1f}°" in heading_row
    payload_row = next(line for line in text.splitlines() if line.startswith("| Payload "))
    assert "immediate" in payload_row and "pump" in payload_row
