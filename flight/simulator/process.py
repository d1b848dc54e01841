"""A simulated vehicle in its own process on a free loopback port, and its log when it stops.

For the tests, the benchmarks and the demo: ``with SimProcess(config) as vehicle``
starts ``python -m flight.simulator`` (the vehicle listens, ``udpin``; an
executor sends to :attr:`url`, ``udpout``), waits until it says it is ready,
and :meth:`stop` ends it (SIGTERM) and reads the log it writes.
"""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

from flight.simulator.config import SimConfig


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class SimProcess:
    """One simulated vehicle process; ``config.url`` and ``log_path`` are set here."""

    def __init__(self, config: SimConfig, listen: bool = True, workdir: Path | None = None):
        self.port = free_udp_port()
        direction = "udpin" if listen else "udpout"
        config.url = f"{direction}:127.0.0.1:{self.port}"
        folder = Path(workdir or tempfile.mkdtemp(prefix="firedrop-sim-"))
        config.log_path = str(folder / f"sim-{config.stack}-{self.port}.json")
        self.config = config
        self.path = folder / f"sim-{config.stack}-{self.port}.config.json"
        config.dump(self.path)
        self.url = f"udpout:127.0.0.1:{self.port}"
        self.process: subprocess.Popen | None = None
        self.log: dict[str, Any] = {}

    def __enter__(self) -> SimProcess:
        self.process = subprocess.Popen(
            [sys.executable, "-m", "flight.simulator", str(self.path)],
            stdout=subprocess.PIPE,
            text=True,
        )
        assert self.process.stdout is not None
        line = self.process.stdout.readline()
        if "simulator ready" not in line:
            self.stop()
            raise RuntimeError(f"the simulated vehicle did not start: {line!r}")
        return self

    def __exit__(self, *exc: Any) -> None:
        self.stop()

    def stop(self) -> dict[str, Any]:
        """End the process (if running) and read its log."""
        if self.process is not None and self.process.poll() is None:
            self.process.terminate()
            self.process.wait(20)
        if not self.log and Path(self.config.log_path).exists():
            self.log = json.loads(Path(self.config.log_path).read_text())
        return self.log
