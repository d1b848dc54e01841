"""``python -m viewer`` as a user runs it: a real process, its checks, its logs (viewer.cli)."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest
from fake_service import EnvelopeHttpService, free_port

from viewer.cli import is_loopback

REPO = Path(__file__).resolve().parents[2]


def _viewer(*args: str, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "viewer", *args],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=REPO,
        **kwargs,
    )


def test_a_non_loopback_bind_is_refused_without_allow_remote():
    result = _viewer("--host", "0.0.0.0", "--port", str(free_port()))
    assert result.returncode == 2
    assert "refusing to serve the viewer on 0.0.0.0" in result.stderr
    assert "no login" in result.stderr and "--allow-remote" in result.stderr
    assert "Traceback" not in result.stderr and result.stdout == ""


@pytest.mark.parametrize(
    ("bad", "says"), [("-1", "outside 0-10 s"), ("60", "outside 0-10 s"), ("soon", "seconds")]
)
def test_a_quiet_period_out_of_range_is_a_usage_error(bad, says):
    result = _viewer("--replan-quiet-s", bad)
    assert result.returncode == 2
    assert "--replan-quiet-s" in result.stderr and says in result.stderr
    assert "Traceback" not in result.stderr


def test_without_viser_it_names_the_install_that_has_it():
    code = (
        "import sys; sys.modules['viser'] = None\n"
        "from viewer.cli import main; raise SystemExit(main(['--port', '1']))"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, cwd=REPO
    )
    assert result.returncode == 2
    assert "needs viser" in result.stderr and "pip install 'firedrop[viewer]'" in result.stderr
    assert "Traceback" not in result.stderr


def test_the_help_shows_the_defaults_and_never_the_api_key():
    result = _viewer("--help", env={**os.environ, "FIREDROP_API_KEY": "secret-key-1234"})
    assert result.returncode == 0
    assert "(default: 8080)" in result.stdout and "(default: 127.0.0.1)" in result.stdout
    assert "examples:\n  python -m viewer --server" in result.stdout
    assert "secret-key-1234" not in result.stdout and "(default: None)" not in result.stdout


@pytest.mark.parametrize(
    ("host", "loopback"),
    [
        ("127.0.0.1", True),
        ("127.10.0.3", True),
        ("::1", True),
        ("[::1]", True),
        ("localhost", True),
        ("0.0.0.0", False),
        ("::", False),
        ("192.168.1.20", False),
        ("viewer.example.org", False),
        ("", False),
    ],
)
def test_only_loopback_addresses_count_as_loopback(host, loopback):
    assert is_loopback(host) is loopback


def _serve(log: Path, *args: str) -> subprocess.Popen:
    """``python -m viewer`` in the background, its output to ``log`` (a pipe could fill)."""
    with open(log, "w") as out:
        return subprocess.Popen(
            [sys.executable, "-m", "viewer", *args],
            cwd=REPO,
            stdout=out,
            stderr=subprocess.STDOUT,
        )


def _wait_until(condition, process: subprocess.Popen, log: Path, what: str) -> None:
    give_up = time.monotonic() + 60.0
    while time.monotonic() < give_up:
        assert process.poll() is None, f"the viewer exited before {what}:\n{log.read_text()}"
        try:
            if condition():
                return
        except httpx.HTTPError:
            pass
        time.sleep(0.3)
    pytest.fail(f"{what}: not within 60 s\n{log.read_text()}")


def _stop(process: subprocess.Popen) -> int:
    """Ctrl-C, as an operator would; the exit code."""
    process.send_signal(signal.SIGINT)
    try:
        return process.wait(30)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait(10)
        pytest.fail("the viewer outlived Ctrl-C by 30 s")


def _page(port: int) -> bool:
    return httpx.get(f"http://127.0.0.1:{port}/", timeout=2.0).status_code == 200


def test_it_serves_on_its_port_and_asks_the_service_it_is_given_with_its_key(tmp_path):
    port, log = free_port(), tmp_path / "viewer.log"
    with EnvelopeHttpService() as service:
        viewer = _serve(
            log,
            *("--server", service.url, "--port", str(port)),
            *("--api-key", "key-of-the-viewer", "--no-banner", "--replan-quiet-s", "0.2"),
        )
        try:
            _wait_until(lambda: _page(port), viewer, log, "its page answered")
            # The envelope note asks the service at start-up, before any plan.
            _wait_until(lambda: service.api_keys, viewer, log, "it asked for the envelope")
        finally:
            code = _stop(viewer)
    assert code == 0, log.read_text()
    assert service.api_keys[0] == "key-of-the-viewer"
    text = log.read_text()
    assert f"127.0.0.1:{port}" not in text, "--no-banner: the URL is not printed"
    assert "Traceback" not in text


def test_allow_remote_serves_says_where_and_warns_in_key_value_lines(tmp_path):
    port, log = free_port(), tmp_path / "viewer.log"
    viewer = _serve(
        log,
        "--host",
        "0.0.0.0",
        "--port",
        str(port),
        "--allow-remote",
        "--server",
        "http://127.0.0.1:9",
    )
    banner = f"firedrop viewer: http://0.0.0.0:{port} (planning service http://127.0.0.1:9)"
    try:
        # The banner comes once the viewer is built and about to wait for Ctrl-C.
        _wait_until(lambda: banner in log.read_text(), viewer, log, "it printed its URL")
        assert _page(port)
    finally:
        code = _stop(viewer)
    text = log.read_text()
    assert code == 0, text
    assert "level=warning logger=firedrop.viewer" in text and "WITHOUT access control" in text
