"""viewer.text.risk: the risk figures in words, and the warning above the threshold."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st
from made_up_plans import make_plan
from risky_plans import loop, with_risk

import schemas
from viewer.text import risk


@given(st.floats(0.0, 0.2), st.floats(1e-5, 0.1))
def test_it_warns_when_a_loops_contact_probability_passes_the_threshold(contact, threshold):
    plan = with_risk(make_plan(), loop(contact=contact))
    assert risk.warns(plan, threshold) == (contact > threshold)
    box = risk.risk_html(plan, threshold)
    assert f"data-warn='{str(contact > threshold).lower()}'" in box
    color = risk.WARNING_COLOR if contact > threshold else risk.CALM_COLOR
    assert f"color:{color}" in box


def test_the_worst_loop_decides_even_when_the_closed_loop_is_safe():
    plan = with_risk(make_plan(), loop(contact=0.0), contact=0.012)  # the open loop's
    assert risk.worst_contact(plan.risk) == ("Open loop, clock", 0.012)
    assert risk.warns(plan) and not risk.warns(plan, 0.05)


def test_the_default_threshold_is_the_issues():
    assert risk.CONTACT_THRESHOLD == 1e-3
    plan = with_risk(make_plan(), loop(contact=0.002))
    assert risk.warns(plan) and "⚠" in risk.risk_html(plan)


def test_the_rows_show_each_loops_figures():
    plan = with_risk(make_plan(), loop(along=(-0.29, 1.19), across=(-0.04, 0.77), contact=0.018))
    rows = risk.risk_rows(plan)
    text = dict(rows)
    closed = text["Closed loop, impact trigger"]
    assert "-0.29 ± 1.19 m along" in closed and "-0.04 ± 0.77 m across" in closed
    f = plan.risk.closed_loop
    assert f"CEP50 {f.cep50_m:.2f} m, CEP90 {f.cep90_m:.2f} m" in closed
    low, high = f.ground_contact_probability.ci95
    contacts = [v for k, v in rows if k.strip() == "ground contact"]
    assert contacts[0] == f"1.8 % (95 %: {100 * low:.1f} %-{100 * high:.1f} %)"
    assert text["Monte Carlo"] == "500 samples, seed 1"


def test_a_plan_without_risk_says_why(plan):
    off = plan.request.model_copy(update={"risk": schemas.RiskSettings(samples=0)})
    unasked = plan.model_copy(update={"request": off})
    assert risk.risk_rows(unasked) == [("Risk", "not assessed (risk.samples = 0)")]
    assert "data-warn='false'" in risk.risk_html(unasked)
    # Asked, but the deadline left no time for it: the plan's omitted says so.
    reason = "the deadline left 0.2 s, the Monte Carlo needs about 1.1 s; raise deadline_s"
    left_out = plan.model_copy(update={"omitted": [schemas.Omission(part="risk", reason=reason)]})
    assert risk.risk_rows(left_out) == [("Risk", f"not assessed: {reason}")]
