"""``firedrop stream`` against a real pymavlink receiver on loopback."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import threading
import time

import pytest
from flight_stack_plans import dive_plan
from pymavlink import mavutil


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_stream_sends_every_setpoint_on_time_and_the_gripper_at_release(tmp_path):
    plan = dive_plan(duration_s=1.5, release_s=0.73)
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(plan))
    port = _free_udp_port()
    receiver = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}")
    got: list[tuple[float, object]] = []
    stop = threading.Event()

    def listen() -> None:
        while not stop.is_set():
            msg = receiver.recv_match(blocking=True, timeout=0.2)
            if msg is not None and msg.get_type() != "BAD_DATA":
                got.append((time.monotonic(), msg))

    thread = threading.Thread(target=listen, daemon=True)
    thread.start()
    try:
        subprocess.run(
            [
                sys.executable,
                "-m",
                "firedrop",
                "stream",
                str(path),
                "--to",
                f"udp:127.0.0.1:{port}",
                "--dt",
                "0.05",
            ],
            check=True,
            timeout=30,
        )
        time.sleep(0.3)
    finally:
        stop.set()
        thread.join(2)
        receiver.close()
    types = [m.get_type() for _, m in got]
    assert types[0] == "HEARTBEAT"
    setpoints = [(t, m) for t, m in got if m.get_type() == "SET_POSITION_TARGET_LOCAL_NED"]
    assert len(setpoints) == 31 + 1  # 0..1.5 s every 0.05 s, plus the release row.
    assert all(m.coordinate_frame == 1 and m.type_mask == 0 for _, m in setpoints)
    first = plan["trajectory"][0]
    assert setpoints[0][1].x == pytest.approx(first["position_m"][1], abs=1e-4)
    assert setpoints[0][1].z == pytest.approx(-first["position_m"][2], abs=1e-4)
    # Arrival times follow time_boot_ms (loopback: within 50 ms).
    t0, m0 = setpoints[0]
    for t, m in setpoints:
        assert (t - t0) == pytest.approx((m.time_boot_ms - m0.time_boot_ms) / 1e3, abs=0.05)
    commands = [(t, m) for t, m in got if m.get_type() == "COMMAND_LONG"]
    assert len(commands) == 1
    t_cmd, cmd = commands[0]
    assert cmd.command == 211 and cmd.param2 == 0
    assert (t_cmd - t0) == pytest.approx(0.73, abs=0.05)
    release_sp = [m for _, m in setpoints if m.time_boot_ms == 730]
    assert len(release_sp) == 1


def test_stream_without_pymavlink_says_how_to_install_it(tmp_path, monkeypatch, capsys):
    from firedrop.cli import main

    path = tmp_path / "plan.json"
    path.write_text(json.dumps(dive_plan(duration_s=0.5, release_s=0.2)))
    monkeypatch.setitem(sys.modules, "pymavlink", None)  # find_spec: not installed.
    assert main(["stream", str(path), "--to", "udp:127.0.0.1:9"]) == 2
    assert "pip install 'pymavlink" in capsys.readouterr().err
    # A dry run needs no MAVLink library: it only prints the schedule.
    assert main(["stream", str(path), "--to", "udp:127.0.0.1:9", "--dry-run"]) == 0


def test_pymavlink_is_a_runtime_dependency():
    """``firedrop stream`` ships with firedrop: pymavlink is not only a test extra."""
    import tomllib
    from pathlib import Path

    project = tomllib.loads((Path(__file__).parents[2] / "pyproject.toml").read_text())["project"]
    assert any(dep.startswith("pymavlink") for dep in project["dependencies"])
