"""The verdict at the top of the summary (viewer.text.verdict): the plan's own, or none."""

from __future__ import annotations

import schemas
from viewer.text import summary
from viewer.text.verdict import verdict_html, verdict_state

NO_GO = schemas.Verdict(
    go=False,
    reasons=[
        schemas.VerdictReason(
            figure="release_failure.hits_terrain",
            value=True,
            threshold=False,
            words="the stuck payload hits the terrain at 4.87 s",
        )
    ],
)


def test_a_plan_without_a_verdict_says_no_verdict_plainly(plan):
    assert plan.verdict is None
    html = verdict_html(plan)
    assert verdict_state(plan) == "none" and 'data-verdict="none"' in html
    assert "NO VERDICT" in html and "judge it from the figures below" in html
    assert "#1b7a35" not in html and "#b42318" not in html  # neither go's nor no-go's colour


def test_a_no_go_is_large_red_and_gives_its_reasons_in_words(plan):
    judged = plan.model_copy(update={"verdict": NO_GO})
    html = verdict_html(judged)
    assert verdict_state(judged) == "no-go" and ">NO-GO</abbr>" in html
    assert "font-size:1.9em" in html and "#b42318" in html
    assert "the stuck payload hits the terrain at 4.87 s" in html
    assert "do not fly this plan" in html
    # First in the summary, before any figure.
    assert summary.summary_html(judged).index("NO-GO") < summary.summary_html(judged).index(
        "Release height"
    )
    go = plan.model_copy(update={"verdict": schemas.Verdict(go=True)})
    assert verdict_state(go) == "go" and ">GO</abbr>" in verdict_html(go)


def test_a_verdict_from_the_service_survives_the_client(plan):
    """The shape the fidelity branch sends: a plan's JSON with ``verdict`` validates, extra
    members of a reason are ignored, a plan without it has none."""
    data = plan.model_dump(mode="json")
    data["verdict"] = {
        "go": False,
        "reasons": [
            {
                "figure": "ground_contact_probability",
                "value": 0.13,
                "threshold": 0.01,
                "words": "ground contact likely",
                "severity": "high",
            }
        ],
    }
    read = schemas.Plan.model_validate(data)
    assert read.verdict is not None and read.verdict.reasons[0].value == 0.13
    data.pop("verdict")
    assert schemas.Plan.model_validate(data).verdict is None
