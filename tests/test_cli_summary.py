"""The one-screen summary of ``firedrop plan``: the plan's own figures, in words."""

import json
import subprocess
import sys

import pytest

from firedrop.summary import LOOPS, plan_line, plan_summary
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
    word = "GO" if plan["verdict"]["go"] else "NO-GO"
    assert text.startswith(f"ball.json: {word}, optimal, heading 0.0 deg")
    # The verdict first: one line per check, before the release.
    lines = text.splitlines()
    assert lines[1].split()[0] == "verdict"
    assert lines.index(next(x for x in lines if "release" in x.split()[:1])) > len(
        plan["verdict"]["reasons"]
    )
    assert "80 samples, seed 4" in text
    for key, label in LOOPS:
        f = plan["risk"][key]
        row = _row(text, label)
        assert f"{f['landing_along_m']['std']:.2f}" in row
        assert f"{f['landing_cross_m']['std']:.2f}" in row
        assert f"{f['cep50_m']:.2f}" in row and f"{f['cep90_m']:.2f}" in row
        low, high = f["ground_contact_probability"]["ci95"]
        assert f"[{100 * low:.1f} %, {100 * high:.1f} %]" in row
    assert len(text.splitlines()) <= 24  # one screen


def test_a_plan_without_risk_says_so_and_a_failed_one_says_why(plan):
    quiet = {k: v for k, v in plan.items() if k != "risk"}
    assert "not assessed" in plan_summary("x", quiet)
    failed = {"status": "infeasible", "reason": "cannot hover", "heading_deg": None}
    assert plan_summary("x", failed) == "x: NO-GO, infeasible\n  cannot hover"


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
