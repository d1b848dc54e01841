"""The one-screen summary of ``firedrop plan``: the plan's own figures, in words."""

import json
import subprocess
import sys

import pytest

from firedrop.summary import LOOPS, plan_line, plan_summary, release_speed_words
from flight.finish import finish
from planner import Planner

REQUEST = {"payload": {"mass_kg": 0.85}, "constraints": {"heading_deg": 0.0}}


@pytest.fixture(scope="module")
def plan() -> dict:
    result = Planner(helper=False).plan({**REQUEST, "risk": {"samples": 80, "seed": 4}})
    assert result.status == "optimal"
    return finish(result.to_dict())


def _row(text: str, label: str) -> str:
    return next(line for line in text.splitlines() if line.strip().startswith(label))


def test_the_summary_shows_each_loops_dispersion_cep_and_contact_probability(plan):
    text = plan_summary("ball.json", plan)
    assert "\nball.json: optimal, heading 0.0 deg" in text
    word = "GO" if plan["verdict"]["go"] else "NO-GO"
    assert text.splitlines()[1].startswith(f"ball.json: {word}: ")  # the finished plan's own
    assert "80 samples, seed 4" in text
    for key, label in LOOPS:
        f = plan["risk"][key]
        row = _row(text, label)
        assert f"{f['landing_along_m']['std']:.2f}" in row
        assert f"{f['landing_cross_m']['std']:.2f}" in row
        assert f"{f['cep50_m']:.2f}" in row and f"{f['cep90_m']:.2f}" in row
        low, high = f["ground_contact_probability"]["ci95"]
        assert f"[{100 * low:.1f} %, {100 * high:.1f} %]" in row
    assert len(text.splitlines()) <= 30  # one screen


def test_a_plan_without_risk_says_so_and_a_failed_one_says_why(plan):
    quiet = {k: v for k, v in plan.items() if k != "risk"}
    assert "not assessed" in plan_summary("x", quiet)
    failed = {"status": "infeasible", "reason": "cannot hover", "heading_deg": None}
    assert plan_summary("x", failed).endswith("\nx: infeasible\n  cannot hover")


def test_firedrop_plan_prints_the_summary_next_to_the_files(tmp_path):
    scenario = tmp_path / "ball.json"
    scenario.write_text(json.dumps({**REQUEST, "risk": {"samples": 40}}))
    out = tmp_path / "out"
    done = subprocess.run(
        [sys.executable, "-m", "firedrop", "plan", str(scenario), "--out-dir", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    written = json.loads((out / "ball.json").read_text())
    assert done.stdout.strip() == f"{plan_line(str(scenario), written)} -> {out / 'ball.json'}"
    detailed = subprocess.run(
        [
            sys.executable,
            "-m",
            "firedrop",
            "plan",
            str(scenario),
            "--out-dir",
            str(out),
            "--details",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    again = json.loads((out / "ball.json").read_text())
    assert plan_summary(str(scenario), again) in detailed.stdout


def test_a_plan_without_risk_says_why_and_lists_what_else_it_left_out(plan):
    reason = "not assessed: 0.10 s of the deadline was left; give a longer deadline_s"
    rushed = {
        **plan,
        "risk": None,
        "omitted": [
            {"part": "risk", "reason": reason},
            {"part": "conventional", "reason": "not planned: no time"},
        ],
    }
    text = plan_summary("ball.json", rushed)
    assert f"risk        {reason}" in text
    assert "omitted     conventional: not planned: no time" in text
    assert "risk.samples = 0" in plan_summary("ball.json", {**plan, "risk": None, "omitted": []})


GO = {"go": True, "reasons": []}
NO_GO = {
    "go": False,
    "reasons": [
        {
            "figure": "release_failure.hits_terrain",
            "value": True,
            "threshold": False,
            "words": "the stuck payload hits the terrain at 4.87 s",
        },
        {
            "figure": "ground_contact_probability",
            "value": 0.13,
            "threshold": 0.01,
            "words": "ground contact likely: 13.0 % against at most 1.0 %",
        },
    ],
}


def test_the_verdict_comes_first_large_with_its_reasons_in_words(plan):
    text = plan_summary("ball.json", {**plan, "verdict": NO_GO})
    rule, head, rule_again, first, second, *rest = text.splitlines()
    assert head == "ball.json: NO-GO: do not fly this plan"
    assert rule == rule_again == "=" * len(head)
    assert first.startswith("  - the stuck payload hits the terrain at 4.87 s")
    assert "release_failure.hits_terrain yes, threshold no" in first
    assert second.startswith("  - ground contact likely") and "threshold 0.01" in second
    assert rest[0].startswith("ball.json: optimal")
    go = plan_summary("ball.json", {**plan, "verdict": GO}).splitlines()
    assert go[1] == "ball.json: GO: fly this plan" and go[3].startswith("ball.json: optimal")
    assert plan_line("ball.json", {**plan, "verdict": NO_GO}).startswith("ball.json: NO-GO, ")


def test_a_plan_without_a_verdict_says_so_plainly(plan):
    plan = {k: v for k, v in plan.items() if k != "verdict"}  # a plan finished before verdicts
    head = plan_summary("ball.json", plan).splitlines()[1]
    assert head == (
        "ball.json: NO VERDICT: this plan carries no go / no-go: judge it from the figures below"
    )
    assert plan_line("ball.json", plan).startswith("ball.json: no verdict, optimal")


def test_the_release_speed_is_the_speed_over_the_ground_with_its_parts(plan):
    import math

    velocity = plan["release"]["velocity_mps"]
    words = release_speed_words(velocity)
    assert words.startswith(f"{math.hypot(*velocity):.1f} m/s over the ground (")
    assert f"{math.hypot(velocity[0], velocity[1]):.1f} m/s horizontal" in words
    assert words in plan_summary("ball.json", plan)


def test_the_summary_says_where_the_drop_can_last_be_called_off(plan):
    gate = plan["abort_gate"]
    line = _row(plan_summary("ball.json", plan), "abort gate")
    assert f"at {gate['time_s']:.2f} s, {gate['height_m']:.1f} m above the terrain" in line
    assert "after it the drop is committed" in line
    assert "docs/glossary.md" in plan_summary("ball.json", plan)
