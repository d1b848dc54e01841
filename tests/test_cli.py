"""The ``firedrop`` command as a user runs it: a real process."""

import subprocess
import sys

SUBCOMMANDS = ("plan", "envelope", "serve", "view", "demo")


def _firedrop(*args: str, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "firedrop", *args],
        capture_output=True,
        text=True,
        timeout=120,
        **kwargs,
    )


def test_help_lists_every_subcommand():
    result = _firedrop("--help")
    assert result.returncode == 0
    for name in SUBCOMMANDS:
        assert name in result.stdout


def test_unknown_subcommand_is_a_usage_error():
    result = _firedrop("fly-into-the-fire")
    assert result.returncode == 2
    assert "invalid choice" in result.stderr


def test_plan_of_a_missing_file_says_which_file(tmp_path):
    missing = tmp_path / "nope.json"
    result = _firedrop("plan", str(missing))
    assert result.returncode != 0
    assert "nope.json" in result.stderr
    assert "Traceback" not in result.stderr


def test_plan_of_an_invalid_request_names_the_field(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"payload": {"mass_kg": -1}}')
    result = _firedrop("plan", str(bad))
    assert result.returncode == 2
    assert "payload.mass_kg" in result.stderr
    assert "Traceback" not in result.stderr
