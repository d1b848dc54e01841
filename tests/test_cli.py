"""The ``firedrop`` command as a user runs it: a real process."""

import subprocess
import sys

SUBCOMMANDS = ("plan", "envelope", "serve", "view", "demo")


def _firedrop(*args: str, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "firedrop", *args],
        capture_output=True,
        text=True,
        timeout=300,  # compile-solvers takes 1-2 min on a slow shared machine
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


def test_view_refuses_a_quiet_period_out_of_range():
    for bad, says in (("-1", "outside 0-10 s"), ("60", "outside 0-10 s"), ("soon", "seconds")):
        result = _firedrop("view", "--replan-quiet-s", bad)
        assert result.returncode == 2, bad
        assert "--replan-quiet-s" in result.stderr and says in result.stderr
        assert "Traceback" not in result.stderr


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


def test_plan_writes_one_plan_per_file(tmp_path):
    import json

    scenarios = tmp_path / "in"
    scenarios.mkdir()
    for name, release in (("ball.json", {"model": "immediate"}), ("pump.json", {"model": "pump"})):
        (scenarios / name).write_text(
            json.dumps(
                {
                    "payload": {"mass_kg": 0.85, "release": release},
                    "constraints": {"heading_deg": 0.0},
                    "nodes": {"approach": 12, "release": 4, "recovery": 12},
                }
            )
        )
    out = tmp_path / "out"
    result = _firedrop(
        "plan", str(scenarios / "ball.json"), str(scenarios / "pump.json"), "--out-dir", str(out)
    )
    assert result.returncode == 0, result.stderr
    for name, model in (("ball.json", "immediate"), ("pump.json", "pump")):
        plan = json.loads((out / name).read_text())
        assert plan["status"] == "optimal"
        assert plan["request"]["payload"]["release"]["model"] == model
        assert plan["verification"]["miss_distance_m"] < 0.5


def test_plan_to_stdout_is_json(tmp_path):
    import json

    scenario = tmp_path / "s.json"
    scenario.write_text(
        json.dumps(
            {
                "payload": {"mass_kg": 0.85},
                "constraints": {"heading_deg": 90.0},
                "nodes": {"approach": 12, "release": 4, "recovery": 12},
            }
        )
    )
    result = _firedrop("plan", str(scenario))
    assert result.returncode == 0, result.stderr
    plan = json.loads(result.stdout)
    assert abs(plan["heading_deg"] - 90.0) < 1e-6


def test_plan_that_cannot_hover_names_the_field(tmp_path):
    scenario = tmp_path / "heavy.json"
    scenario.write_text('{"payload": {"mass_kg": 2.0}}')
    result = _firedrop("plan", str(scenario))
    assert result.returncode == 2
    assert "payload.mass_kg" in result.stderr and "cannot hover" in result.stderr
    assert "Traceback" not in result.stderr


def test_envelope_prints_the_paper_figures(tmp_path):
    import math

    scenario = tmp_path / "s.json"
    scenario.write_text('{"payload": {"mass_kg": 0.85}}')
    result = _firedrop("envelope", str(scenario))
    assert result.returncode == 0, result.stderr
    g = 9.80665
    v_nd = math.sqrt(40.8 * math.sin(math.acos(3.87 * g / 40.8)) / 0.17)
    assert "40.80 N" in result.stdout
    assert f"v_nd={v_nd:.2f} m/s" in result.stdout
    assert f"v_max={math.sqrt(40.8 / 0.17):.2f} m/s" in result.stdout


def test_compile_solvers_fills_the_cache(tmp_path):
    # The Dockerfile runs `firedrop compile-solvers` (default nodes) at build time.
    env = {**__import__("os").environ, "FIREDROP_SOLVER_CACHE": str(tmp_path)}
    result = _firedrop("compile-solvers", "--nodes", "8", "2", "8", env=env)
    assert result.returncode == 0, result.stderr
    libraries = sorted(p.name for p in tmp_path.glob("*.so"))
    # 3 release models x (fixed, free heading); at 8 nodes the sweep mesh is the
    # fixed one, and shares its library. Then the 3 re-flight steps.
    assert len(libraries) == 9
    assert any(name.startswith("drop_bucket_8_2_8_free") for name in libraries)
    assert sum(name.startswith("flight_") for name in libraries) == 3
    again = _firedrop("compile-solvers", "--nodes", "8", "2", "8", env=env)
    assert again.returncode == 0 and again.stdout.count("cached") == 10


def _free_port() -> int:
    import socket

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def test_demo_runs_service_and_viewer_and_stops_on_ctrl_c(tmp_path):
    # `make demo` runs exactly this command (with ports 8000 and 8080).
    import os
    import signal
    import time

    import httpx

    service, viewer = _free_port(), _free_port()
    env = {**os.environ, "FIREDROP_DATA_DIR": str(tmp_path / "var"), "FIREDROP_WORKERS": "1"}
    demo = subprocess.Popen(
        [sys.executable, "-m", "firedrop", "demo", "--port", str(service),
         "--viewer-port", str(viewer)],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        up = {"service": False, "viewer": False}
        while time.monotonic() < deadline and not all(up.values()):
            for name, url in (("service", f"http://127.0.0.1:{service}/readyz"),
                              ("viewer", f"http://127.0.0.1:{viewer}/")):  # fmt: skip
                try:
                    up[name] = up[name] or httpx.get(url, timeout=2).status_code == 200
                except httpx.HTTPError:
                    continue  # not listening yet: poll again
            time.sleep(0.5)
        assert up == {"service": True, "viewer": True}
    finally:
        demo.send_signal(signal.SIGINT)
        output, _ = demo.communicate(timeout=60)
    assert demo.returncode == 0, output
    assert f"http://127.0.0.1:{service}/docs" in output
    assert f"http://127.0.0.1:{viewer}" in output
    assert "Traceback" not in output
