"""The ``firedrop`` command as a user runs it: a real process."""

import subprocess
import sys

import pytest

SUBCOMMANDS = ("plan", "envelope", "fly", "stream", "serve", "view", "demo")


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


def test_plan_with_a_library_file_that_is_not_there_says_what_to_give(tmp_path):
    import os

    request = tmp_path / "drop.json"
    request.write_text('{"payload": {"mass_kg": 0.85}}')
    env = {**os.environ, "FIREDROP_LIBRARY": str(tmp_path / "dives.npz")}
    result = _firedrop("plan", str(request), env=env)
    assert result.returncode == 2
    assert f"FIREDROP_LIBRARY={tmp_path / 'dives.npz'}: no such library file" in result.stderr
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
    lines = result.stdout.splitlines()
    assert len(lines) == 2  # one line per plan
    runs = (("ball.json", "immediate"), ("pump.json", "pump"))
    for line, (name, model) in zip(lines, runs, strict=True):
        plan = json.loads((out / name).read_text())
        assert plan["status"] == "optimal"
        assert plan["request"]["payload"]["release"]["model"] == model
        assert plan["verification"]["miss_distance_m"] < 0.5
        check, release = plan["verification"], plan["release"]
        # The plan's own verdict first.
        word = "GO" if plan["verdict"]["go"] else "NO-GO"
        assert line.startswith(f"{scenarios / name}: {word}, optimal, heading 0.0 deg, ")
        assert f"release at {release['time_s']:.2f} s" in line
        assert f"miss {check['miss_distance_m']:.2f} m" in line
        assert f"clearance {check['min_clearance_m']:.2f} m" in line
        assert f"solved in {plan['solver']['wall_ms'] / 1e3:.2f} s" in line
        assert line.endswith(f" -> {out / name}")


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
    # The Dockerfile runs `firedrop compile-solvers` (default nodes, every model) at build
    # time. One model here (--model): every model's problems are the same loop, and the
    # three took 94 s of the suite's 33 min; the others' are listed and left alone. The
    # smallest nodes a request takes (4/2/4): gcc's time grows with them.
    env = {**__import__("os").environ, "FIREDROP_SOLVER_CACHE": str(tmp_path)}
    command = ("compile-solvers", "--nodes", "4", "2", "4", "--no-conventional")
    command += ("--model", "immediate")
    result = _firedrop(*command, env=env)
    assert result.returncode == 0, result.stderr
    libraries = sorted(p.name for p in tmp_path.glob("*.so"))
    # The immediate release x (fixed, free heading); at 4 nodes the sweep mesh is the
    # fixed one, and shares its library. Then the 3 re-flight steps (one "n of N" line),
    # every model's: every plan's verification flies them.
    assert len(libraries) == 5, libraries
    assert any(name.startswith("drop_immediate_4_0_4_fixed") for name in libraries)
    assert not any(name.startswith(("drop_bucket", "drop_pump")) for name in libraries)
    assert sum(name.startswith("flight_") for name in libraries) == 3
    assert "compiling 3 solver libraries" in result.stdout
    # The re-flight steps first (seconds; every plan flies them), then the default
    # request's problems: the immediate release's, heading free first.
    lines = [line for line in result.stdout.splitlines() if line.startswith("compiled ")]
    assert lines[0].startswith("compiled 1 of 3: re-flight steps")
    assert lines[1].startswith("compiled 2 of 3: drop_immediate_4_0_4_free")
    built = {p.name: p.stat().st_mtime_ns for p in tmp_path.glob("*.so")}
    again = _firedrop(*command, env=env)
    assert again.returncode == 0 and "compiling 0 solver libraries" in again.stdout
    assert {p.name: p.stat().st_mtime_ns for p in tmp_path.glob("*.so")} == built


def test_compile_solvers_models_are_the_planners():
    from firedrop.cli import COMPILE_MODELS
    from planner.model.release import RELEASE_MODELS

    assert COMPILE_MODELS == RELEASE_MODELS
    refused = _firedrop("compile-solvers", "--model", "hose")
    assert refused.returncode == 2 and "--model: invalid choice: 'hose'" in refused.stderr
    # The profile models a request can name: power_law, log_law, layers<2..50>.
    for bad in ("gust", "layers1", "layers51"):
        refused = _firedrop("compile-solvers", "--wind-profile", bad)
        assert refused.returncode == 2, bad
        assert f"'{bad}' is not a wind profile model" in refused.stderr
        assert "layers<K> (K the profile's layers, 2 to 50" in refused.stderr


def _free_port() -> int:
    import socket

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def test_demo_prints_its_banner_once_when_both_are_up_and_stops_on_ctrl_c(tmp_path):
    # `make demo` runs exactly this command (with ports 8000 and 8080).
    import os
    import signal
    import threading

    import httpx

    service, viewer = _free_port(), _free_port()
    env = {**os.environ, "FIREDROP_DATA_DIR": str(tmp_path / "var"), "FIREDROP_WORKERS": "1"}
    demo = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "firedrop",
            "demo",
            "--port",
            str(service),
            "--viewer-port",
            str(viewer),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
    )
    lines: list[str] = []
    up_at_banner: list[int] = []
    banner = f"firedrop service: http://127.0.0.1:{service}/docs"
    shown = threading.Event()

    def read() -> None:
        assert demo.stdout is not None
        for line in demo.stdout:
            lines.append(line)
            if line.startswith(banner):
                # The banner must not come before the service can plan and the viewer answers.
                for url in (f"http://127.0.0.1:{service}/readyz", f"http://127.0.0.1:{viewer}/"):
                    up_at_banner.append(httpx.get(url, timeout=5).status_code)
                shown.set()

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    try:
        assert shown.wait(240), "".join(lines)
    finally:
        demo.send_signal(signal.SIGINT)
        demo.wait(60)
        reader.join(10)
    output = "".join(lines)
    assert demo.returncode == 0, output
    assert up_at_banner == [200, 200]
    assert output.count(banner) == 1
    assert output.count(f"firedrop viewer:  http://127.0.0.1:{viewer}") == 1
    # The viewer's URL once in all: not in viser's box, nor in the viewer's own line.
    assert output.count(f"127.0.0.1:{viewer}") == 1, output
    assert "Traceback" not in output


def test_version_is_the_package_version():
    from firedrop import __version__

    result = _firedrop("--version")
    assert result.returncode == 0 and result.stdout.strip() == f"firedrop {__version__}"


def test_help_shows_the_defaults_and_examples_and_never_the_api_key():
    import os

    env = {**os.environ, "FIREDROP_API_KEY": "secret-key-1234"}
    for command, default in (
        ("plan", "(default: 10.0)"),
        ("serve", "(default: 8000)"),
        ("list", "(default: 20)"),
        ("view", "(default: 8080)"),
        ("fly", "(default: 50.0)"),
    ):
        result = _firedrop(command, "--help", env=env)
        assert result.returncode == 0
        assert default in result.stdout, command
        assert f"examples:\n  firedrop {command}" in result.stdout, command
        assert "secret-key-1234" not in result.stdout
        assert "(default: None)" not in result.stdout
    top = _firedrop("--help").stdout
    assert "examples (" in top and "firedrop export PLAN_ID --format mrs" in top


def test_view_refuses_a_non_loopback_bind_without_allow_remote():
    result = _firedrop("view", "--host", "0.0.0.0", "--port", str(_free_port()))
    assert result.returncode == 2
    assert "refusing" in result.stderr and "--allow-remote" in result.stderr
    assert "no login" in result.stderr


def test_view_with_allow_remote_serves_and_warns(tmp_path):
    import signal
    import time

    import httpx

    port = _free_port()
    log = tmp_path / "view.log"
    with open(log, "w") as out:
        view = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "firedrop",
                "view",
                "--host",
                "0.0.0.0",
                "--port",
                str(port),
                "--allow-remote",
                "--server",
                "http://127.0.0.1:9",
            ],
            stdout=out,
            stderr=subprocess.STDOUT,
        )
        try:
            give_up, up = time.monotonic() + 60, False
            while not up and time.monotonic() < give_up and view.poll() is None:
                try:
                    up = httpx.get(f"http://127.0.0.1:{port}/", timeout=2).status_code == 200
                except httpx.HTTPError:
                    time.sleep(0.3)
            assert up, log.read_text()
        finally:
            # At once: the page answers before the app is built, so this Ctrl-C often lands
            # while it is still being built, which must stop it as cleanly as a later one.
            view.send_signal(signal.SIGINT)
            try:
                code = view.wait(30)
            except subprocess.TimeoutExpired:
                view.kill()
                view.wait(10)
                pytest.fail(f"the viewer outlived Ctrl-C by 30 s:\n{log.read_text()}")
    text = log.read_text()
    assert "level=warning logger=firedrop.viewer" in text and "WITHOUT access control" in text
    assert code == 0 and "Traceback" not in text, text


# Against a real service: the commands that talk to one.

SMALL = {"payload": {"mass_kg": 0.85}, "nodes": {"approach": 12, "release": 4, "recovery": 12}}


@pytest.fixture(scope="module")
def service(tmp_path_factory):
    from service_harness import serving

    with serving(tmp_path_factory.mktemp("cli") / "data", env={"FIREDROP_WORKERS": "1"}) as server:
        yield server


@pytest.fixture(scope="module")
def stored_plan(service, tmp_path_factory) -> tuple:
    import json

    import httpx

    from firedrop.client import FiredropClient

    with FiredropClient(service.url, timeout=120) as client:
        made = client.plan(SMALL, deadline_s=10)  # polls past a 202 on a loaded machine
    plan = httpx.get(f"{service.url}/v1/plans/{made.id}", timeout=30).json()  # as stored
    assert plan["status"] == "optimal"
    path = tmp_path_factory.mktemp("plans") / "plan.json"
    path.write_text(json.dumps(plan))
    return plan, path


def test_list_shows_the_services_plans(service, stored_plan):
    plan, _ = stored_plan
    result = _firedrop("list", "--server", service.url, "--limit", "5")
    assert result.returncode == 0, result.stderr
    header, *rows = result.stdout.splitlines()
    assert header.split()[:3] == ["id", "created", "(UTC)"]
    row = next(r for r in rows if r.startswith(plan["id"]))
    assert "optimal" in row and "immediate" in row
    assert f"{plan['verification']['miss_distance_m']:.2f}" in row


def test_export_of_a_file_and_of_its_id_are_the_services_text(service, stored_plan, tmp_path):
    import httpx

    plan, path = stored_plan
    for fmt, dt in (("csv", "0.1"), ("mrs", None), ("px4", "0.05")):
        query = {"format": fmt, **({"dt": dt} if dt else {})}
        wanted = httpx.get(
            f"{service.url}/v1/plans/{plan['id']}/trajectory", params=query, timeout=30
        ).text
        dt_args = ["--dt", dt] if dt else []
        local = _firedrop("export", str(path), "--format", fmt, *dt_args)
        assert local.returncode == 0, local.stderr
        assert local.stdout == wanted, fmt
        out = tmp_path / f"drop.{fmt}"
        remote = _firedrop(
            "export",
            plan["id"],
            "--format",
            fmt,
            *dt_args,
            "--server",
            service.url,
            "--out",
            str(out),
        )
        assert remote.returncode == 0, remote.stderr
        assert out.read_text() == wanted and str(out) in remote.stderr


def test_the_cli_words_each_mistake_as_the_service_does(service, stored_plan, tmp_path):
    import json

    import httpx

    plan, path = stored_plan
    bad = {"payload": {"mass_kg": -1, "colour": "red"}, "nodez": 3, "start": {"distance_m": "40"}}
    scenario = tmp_path / "bad.json"
    scenario.write_text(json.dumps(bad))
    problem = httpx.post(service.url + "/v1/plans", json=bad, timeout=10).json()
    said = {f"  {e['loc']}: {e['message']}" for e in problem["errors"]}
    for where in ([], ["--server", service.url]):
        result = _firedrop("plan", str(scenario), *where)
        assert result.returncode == 2
        assert set(result.stderr.splitlines()[1:]) == said

    query = {"format": "bogus", "dt": "0"}
    problem = httpx.get(
        f"{service.url}/v1/plans/{plan['id']}/trajectory", params=query, timeout=10
    ).json()
    said = {f"  {e['loc']}: {e['message']}" for e in problem["errors"]}
    for target in (str(path), plan["id"]):
        result = _firedrop(
            "export", target, "--format", "bogus", "--dt", "0", "--server", service.url
        )
        assert result.returncode == 2
        assert set(result.stderr.splitlines()[1:]) == said


def test_list_and_export_say_what_the_service_refused(service):
    listing = _firedrop("list", "--server", service.url, "--limit", "0")
    assert listing.returncode == 1 and "limit: must be at least 1 (got 0)" in listing.stderr
    missing = _firedrop("export", "no-such-plan", "--format", "csv", "--server", service.url)
    assert missing.returncode == 1 and "there is no plan no-such-plan" in missing.stderr
    assert "Traceback" not in listing.stderr + missing.stderr


def test_an_export_the_plan_cannot_make_names_its_field_once(service, stored_plan):
    plan, path = stored_plan  # planned without a target: no mission can be placed
    for source in (str(path), plan["id"]):
        result = _firedrop("export", source, "--format", "qgc", "--server", service.url)
        assert result.returncode != 0
        assert result.stderr.count("request.target") == 1, result.stderr
        assert "Traceback" not in result.stderr


# The examples the README and --help give run as written.

REPO = __import__("pathlib").Path(__file__).resolve().parents[1]


def _named_examples(text: str) -> set[str]:
    import re

    return set(re.findall(r"examples/[\w.-]+\.json", text))


def test_every_example_file_the_readme_and_help_name_ships_and_validates():
    import json

    import schemas

    helps = [_firedrop("--help").stdout] + [
        _firedrop(name, "--help").stdout
        for name in ("plan", "export", "envelope", "stream", "sweep")
    ]
    readme = (REPO / "README.md").read_text()
    named = _named_examples(readme) | _named_examples("".join(helps))
    assert {"examples/scenario.json", "examples/geodetic.json"} <= named
    for name in sorted(named):
        path = REPO / name
        assert path.is_file(), f"{name} is named but not shipped"
        # A sortie's file is a sortie request; every other example a plan request.
        model = schemas.SortieRequest if "sortie" in path.name else schemas.PlanRequest
        model.model_validate(json.loads(path.read_text()))


def test_the_readme_shows_the_scenario_file_it_posts():
    import json
    import re

    readme = (REPO / "README.md").read_text()
    shown = re.search(r"`examples/scenario.json` is .*?\n\n```json\n(.*?)```", readme, re.S)
    assert shown, "the README shows examples/scenario.json"
    assert json.loads(shown.group(1)) == json.loads((REPO / "examples/scenario.json").read_text())
    # Every export format is listed where the README lists them.
    from flight.exports import FORMATS

    formats = readme.split("The formats of `GET /v1/plans/{id}/trajectory?format=`:")[1][:400]
    assert all(f"`{fmt}`" in formats for fmt in FORMATS)


def test_the_readmes_offline_chain_runs_as_written(tmp_path):
    import json

    plans = tmp_path / "plans"
    planned = _firedrop(
        "plan", "examples/geodetic.json", "--out-dir", str(plans), "--deadline", "20", cwd=REPO
    )
    assert planned.returncode == 0, planned.stderr
    plan = json.loads((plans / "geodetic.json").read_text())
    assert plan["abort_gate"] is not None
    mission = _firedrop(
        "export", str(plans / "geodetic.json"), "--format", "qgc", "--out", str(tmp_path / "d")
    )
    assert mission.returncode == 0, mission.stderr
    note = json.loads((tmp_path / "d").read_text())["firedrop"]["note"]
    assert "will not reach the target as planned" in note


def test_sweep_without_ray_plans_locally_or_says_what_to_install(monkeypatch, capsys):
    from firedrop import cli, sweep

    monkeypatch.setattr(sweep, "ray_installed", lambda: False)
    pool, note = sweep.choose_pool("auto", None)
    assert pool == "processes" and "Ray is not installed" in note
    assert "pip install 'firedrop[ray]'" in note
    for asked in (("ray", None), ("auto", "10.0.0.5:6379")):
        with pytest.raises(sweep.SweepError, match=r"pip install 'firedrop\[ray\]'"):
            sweep.choose_pool(*asked)

    def no_pool(*args, **kwargs):
        raise AssertionError("the refusal comes before any pool starts")

    monkeypatch.setattr(sweep, "make_pool", no_pool)
    assert cli.main(["sweep", "--pool", "ray", "--wind", "0"]) == 2
    said = capsys.readouterr().err
    assert "make demo installs the service and the viewer only" in said
    assert "--pool processes" in said and "FIREDROP_POOL" not in said
    monkeypatch.setattr(sweep, "ray_installed", lambda: True)
    assert sweep.choose_pool("auto", None) == ("ray", None)


def test_plan_over_a_local_dem(tmp_path):
    import json

    from dem_files import LAT0, LON0, ridge, site_tiff

    dem = tmp_path / "ridge site.tif"
    dem.write_bytes(site_tiff(ridge, half_m=250.0))
    scenario = tmp_path / "s.json"
    scenario.write_text(
        json.dumps(
            {
                "payload": {"mass_kg": 0.85},
                "target": {"lat_deg": LAT0, "lon_deg": LON0},
                "constraints": {"heading_deg": 0.0},
                "risk": {"samples": 0},
                "conventional": {"enabled": False},
            }
        )
    )
    out = tmp_path / "out"
    args = ("plan", str(scenario), "--dem", str(dem), "--out-dir", str(out))
    undeclared = _firedrop(*args)
    assert undeclared.returncode == 2 and "egm96 for SRTM" in undeclared.stderr
    assert "(--vertical-datum)" in undeclared.stderr
    result = _firedrop(*args, "--vertical-datum", "egm96")
    assert result.returncode == 0, result.stderr
    plan = json.loads((out / "s.json").read_text())
    assert plan["status"] == "optimal"
    assert plan["request"]["environment"]["terrain"]["dem_id"] == "ridge_site"
    assert plan["site"]["plane_would_hit"] and plan["site"]["vertical_datum"] == "egm96"
    # The target gave no height: it stands on the DEM's ground (300 m EGM96), not at 0 m.
    target = plan["request"]["target"]
    assert (target["alt_m"], target["alt_datum"]) == (plan["site"]["target_ground_m"], "amsl")
    assert 299.0 < target["alt_m"] < 313.0
