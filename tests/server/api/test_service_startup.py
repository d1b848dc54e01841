"""Starting the service: who may bind where, with which keys, and the Dockerfile's command."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest
from service_harness import REPO, free_port, small_request

ROOT = os.geteuid() == 0


def _env(tmp_path: Path, **extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("FIREDROP_")}
    env.update({"FIREDROP_DATA_DIR": str(tmp_path / "data"), "FIREDROP_WORKERS": "1"})
    env.update(extra)
    return env


def _serve(
    args: list[str], env: dict[str, str], timeout: float = 60
) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "firedrop", "serve", *args],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def test_public_bind_without_keys_refuses_to_start(tmp_path):
    result = _serve(["--host", "0.0.0.0", "--port", str(free_port())], _env(tmp_path))
    assert result.returncode == 2
    assert "refusing to serve on 0.0.0.0 without API keys" in result.stderr
    assert "FIREDROP_API_KEYS" in result.stderr
    assert "Traceback" not in result.stderr


def test_public_bind_without_keys_when_explicitly_allowed(make_server):
    server = make_server(host="0.0.0.0", env={"FIREDROP_ALLOW_UNAUTHENTICATED": "true"}).start()
    server.wait_healthy()
    assert "WITHOUT API keys" in server.log()


def test_loopback_demo_runs_without_keys_and_says_so(make_server):
    server = make_server().start()
    server.wait_healthy()
    assert "WITHOUT API keys" in server.log()
    accepted = httpx.post(
        server.url + "/v1/plans", params={"wait": "false"}, json=small_request(), timeout=30
    )
    assert accepted.status_code == 202


def test_bad_setting_names_the_variable(tmp_path):
    result = _serve(["--port", str(free_port())], _env(tmp_path, FIREDROP_WORKERS="0"))
    assert result.returncode == 2
    assert "FIREDROP_WORKERS" in result.stderr
    assert "Traceback" not in result.stderr


def test_a_library_file_that_is_not_there_is_a_clear_error(tmp_path):
    missing = tmp_path / "dives.npz"
    result = _serve(["--port", str(free_port())], _env(tmp_path, FIREDROP_LIBRARY=str(missing)))
    assert result.returncode == 2
    assert "FIREDROP_LIBRARY" in result.stderr and "no such library file" in result.stderr
    assert "give on (the shipped library), off" in result.stderr
    assert "Traceback" not in result.stderr


def test_unusable_data_dir_is_a_clear_error(tmp_path):
    result = _serve(
        ["--port", str(free_port())],
        _env(tmp_path, FIREDROP_DATA_DIR="/proc/firedrop-cannot-be-here"),
    )
    assert result.returncode == 1
    assert "cannot create the data directory" in result.stderr
    assert "Traceback" not in result.stderr


def test_cors_when_configured(make_server):
    server = make_server(env={"FIREDROP_CORS_ORIGINS": "https://ops.example"}).start()
    server.wait_healthy()
    allowed = httpx.options(
        server.url + "/v1/plans",
        headers={"Origin": "https://ops.example", "Access-Control-Request-Method": "POST"},
    )
    assert allowed.headers["access-control-allow-origin"] == "https://ops.example"
    other = httpx.get(server.url + "/healthz", headers={"Origin": "https://evil.example"})
    assert "access-control-allow-origin" not in other.headers


def _dockerfile_command() -> list[str]:
    text = (REPO / "Dockerfile").read_text()
    match = re.search(r"^CMD (\[.*\])\s*$", text, re.MULTILINE)
    assert match, "the Dockerfile has a CMD in exec form"
    return json.loads(match.group(1))


def test_dockerfile_command_is_the_tested_one():
    assert _dockerfile_command() == ["firedrop", "serve", "--host", "0.0.0.0", "--port", "8000"]


def _image_env(tmp_path: Path, **extra: str) -> dict[str, str]:
    env = _env(tmp_path, **extra)
    env.pop("FIREDROP_WORKERS")
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    return env


def test_dockerfile_command_refuses_without_keys(tmp_path):
    command = _dockerfile_command()
    result = subprocess.run(
        command, env=_image_env(tmp_path), capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 2
    assert "FIREDROP_API_KEYS" in result.stderr


@pytest.mark.skipif(
    not ROOT or not shutil.which("unshare"),
    reason="port 8000 is tested in its own network namespace (root)",
)
def test_dockerfile_command_serves_with_keys(make_server, tmp_path):
    # Port 8000 of this machine may be taken; a fresh network namespace has its own.
    command = _dockerfile_command()
    up = 'ip link set lo up && exec "$@"'
    env = _image_env(tmp_path, FIREDROP_API_KEYS="docker-key", FIREDROP_WORKERS="1")
    server = make_server(
        "docker", env=env, argv=command, prefix=["unshare", "-n", "sh", "-c", up, "sh"]
    ).start()
    probe = (
        "import urllib.request, sys; "
        "print(urllib.request.urlopen('http://127.0.0.1:8000/healthz', timeout=4).read())"
    )
    give_up = time.monotonic() + 60
    answer = None
    while time.monotonic() < give_up:
        assert server.process.poll() is None, server.log()
        answer = subprocess.run(
            ["nsenter", "-t", str(server.process.pid), "-n", sys.executable, "-c", probe],
            capture_output=True,
            text=True,
            timeout=30,
        )
        if answer.returncode == 0:
            break
        time.sleep(0.3)
    assert answer is not None and answer.returncode == 0, server.log()
    assert '"status":"ok"' in answer.stdout
    assert "API keys configured" in server.log()


def test_a_second_service_on_one_sqlite_directory_refuses_to_start(make_server):
    first = make_server("shared")
    first.start().wait_ready()
    second = make_server("shared", log_name="second.log").start()
    assert second.process is not None
    assert second.process.wait(120) == 1
    log = second.log()
    assert f"another firedrop service (pid {first.process.pid})" in log
    assert "FIREDROP_DATA_DIR" in log and "FIREDROP_DATABASE_URL" in log
    assert "Traceback" not in log
    # The first one carries on, and a job it accepts stays its own.
    assert first.post_plan(small_request(), deadline_s=5).status_code == 201
    assert httpx.get(first.url + "/readyz", timeout=10).status_code == 200
