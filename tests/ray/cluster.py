"""A real Ray cluster on loopback for the tests: a head node and a worker node, one CPU each.

Started with the ``ray`` command of the interpreter running the tests (so its
workers import this checkout), stopped with ``ray stop``. Two nodes, so a task
really can land on another node than the head, as it would across machines.

Token authentication is on, as Ray 2.61 (installed here) requires by default and as
compose.yaml deploys it: the cluster's token is in ``RAY_AUTH_TOKEN`` of this
process, so the ``ray`` commands, the in-process drivers and every service the
tests start join with it (older Rays ignore the variable).

The nodes are started with the suite's ``FIREDROP_WARM_UP_NODES``: a solver actor is a
worker process of its node's raylet and reads the raylet's environment, not the
service's, so without it every actor (and every restart after a kill) warmed up the
default request's problems, three times the cost of the tests' small ones.
"""

from __future__ import annotations

import os
import secrets
import subprocess
import sys
import time
from pathlib import Path

from service_harness import WARM_UP_NODES, free_port

RAY = Path(sys.executable).with_name("ray")
START_TIMEOUT_S = 120.0


def _ray(*args: str, timeout_s: float = START_TIMEOUT_S) -> str:
    done = subprocess.run(
        [str(RAY), *args],
        capture_output=True,
        text=True,
        timeout=timeout_s,
        env={
            "FIREDROP_WARM_UP_NODES": WARM_UP_NODES,
            **os.environ,
            "RAY_USAGE_STATS_ENABLED": "0",
        },
    )
    if done.returncode != 0:
        raise RuntimeError(f"ray {' '.join(args)} failed ({done.returncode}):\n{done.stderr}")
    return done.stdout


class RayCluster:
    """``ray start --head`` plus one ``ray start --address`` worker node, on 127.0.0.1."""

    def __init__(self, cpus_per_node: int = 1) -> None:
        if not RAY.exists():
            raise RuntimeError(f"{RAY} is missing: install the ray extra (pip install -e '.[ray]')")
        self.port = free_port()
        self.address = f"127.0.0.1:{self.port}"
        self.cpus_per_node = cpus_per_node

    def start(self) -> RayCluster:
        os.environ["RAY_AUTH_TOKEN"] = secrets.token_hex(32)
        common = [
            "--num-cpus",
            str(self.cpus_per_node),
            "--node-ip-address",
            "127.0.0.1",
            "--disable-usage-stats",
        ]
        _ray("start", "--head", "--port", str(self.port), "--include-dashboard=false", *common)
        _ray("start", "--address", self.address, *common)
        self._wait_nodes(2)
        return self

    def _wait_nodes(self, count: int) -> None:
        give_up = time.monotonic() + START_TIMEOUT_S
        while time.monotonic() < give_up:
            status = _ray("status", "--address", self.address, timeout_s=30)
            if status.count("node_") >= count:
                return
            time.sleep(0.5)
        raise RuntimeError(f"the Ray cluster at {self.address} has not {count} nodes:\n{status}")

    def stop(self) -> None:
        _ray("stop", "--force", timeout_s=60)


def actor_pids(method: str | None = None) -> list[int]:
    """PIDs of this machine's solver actors; with ``method``, those running it now.

    Ray names an actor's process ``ray::SolverActor`` and, while a method runs,
    ``ray::SolverActor.<method>``.
    """
    title = "ray::SolverActor" + (f".{method}" if method else "")
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            command = (entry / "cmdline").read_bytes().split(b"\0")[0].decode(errors="replace")
        except OSError:
            continue
        if command.startswith(title):
            pids.append(int(entry.name))
    return pids
