"""The summary panel and the comparison (viewer.text.summary)."""

import math

from made_up_plans import make_plan

from viewer.text import summary


def test_summary_shows_heading_and_release_figures(plan):
    rows = dict(summary.summary_rows(plan))
    assert rows["Plan"] == plan.id
    assert summary.summary_rows(plan)[0][0] == "Status"  # the id decides nothing: last
    assert rows["Heading"] == f"{plan.heading_deg:.1f}° (compass, clockwise from north)"
    release = plan.release
    assert rows["Release height"].startswith(f"{release.height_above_terrain_m:.1f} m")
    assert rows["Release distance"].startswith(f"{release.horizontal_distance_m:.1f} m")
    # One release speed: |v| over the ground, as the command line says it, with its parts.
    speed = math.hypot(*release.velocity_mps)
    assert rows["Release speed"].startswith(f"{speed:.1f} m/s over the ground")
    assert f"{math.hypot(*release.velocity_mps[:2]):.1f} m/s horizontal" in rows["Release speed"]
    assert rows["Fall time"] == f"t_ff {release.fall_time_s:.2f} s"
    gate = plan.abort_gate
    assert rows["Abort gate"].startswith(f"at {gate.time_s:.2f} s, {gate.height_m:.1f} m above")
    assert rows["Miss distance"].startswith(f"{plan.verification.miss_distance_m:.2f} m")
    assert rows["Min clearance"].startswith(f"{plan.verification.min_clearance_m:.1f} m")


def test_peak_speed_is_set_against_v_nd_as_a_gain(plan):
    text = dict(summary.summary_rows(plan))["Peak speed"]
    gain = plan.peak_horizontal_speed_mps / plan.envelope.loaded.v_nd_mps
    assert f"{plan.peak_horizontal_speed_mps:.1f} m/s horizontal" in text
    assert f"{abs(gain - 1) * 100:.0f} % {'above' if gain >= 1 else 'below'} v_nd" in text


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


def test_the_html_puts_the_verdict_first_and_explains_each_symbol(plan):
    text = summary.summary_html(plan)
    assert text.index("firedrop-verdict") < text.index("firedrop-summary")
    assert 'data-verdict="none"' in text and "NO VERDICT" in text
    assert f'data-plan-id="{plan.id}"' in text
    # Every symbol of the rows has its hover text.
    from viewer.text.glossary import GLOSSARY, symbols_in

    for _, value in summary.summary_rows(plan):
        for symbol in symbols_in(value):
            assert f'title="{GLOSSARY[symbol]}"' in text.replace("&#x27;", "'"), symbol
    # The paper's misprint of v_nd is in v_nd's hover text, not on every summary.
    assert plan.envelope.note not in text and "7.9 m/s" in GLOSSARY["v_nd"]


def test_a_stale_summary_says_so_on_top_and_is_greyed(plan):
    text = summary.summary_html(plan, stale="changed since it was planned: payload 1 kg")
    assert text.startswith('<div class="firedrop-stale-note"')
    assert "NOT THE CURRENT INPUTS: changed since it was planned: payload 1 kg" in text
    assert f'<div class="firedrop-stale" style="{summary.STALE_STYLE}">' in text


def test_comparison_puts_two_plans_side_by_side(plan, pump_plan):
    text = summary.comparison_markdown(plan, pump_plan)
    assert f"A: {plan.id}" in text and f"B: {pump_plan.id}" in text
    heading_row = next(line for line in text.splitlines() if line.startswith("| Heading "))
    assert f"{plan.heading_deg:.1f}°" in heading_row
    assert f"{pump_plan.heading_deg:.1f}°" in heading_row
    payload_row = next(line for line in text.splitlines() if line.startswith("| Payload "))
    assert "immediate" in payload_row and "pump" in payload_row
