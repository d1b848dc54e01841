"""The harness of the service tests: a real ``firedrop serve`` process on a free port.

Every server here is the real thing: the CLI in a subprocess, uvicorn, the
worker pool with the real planner, a SQLite file in a temporary directory.
The suite's fixtures on it (``service``, ``make_server``, ``client``, ``http``)
are in tests/conftest.py; a test module's own server is ``with serving(...)``.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx

REPO = Path(__file__).resolve().parents[1]
API_KEY = "test-key-1"
OTHER_KEY = "test-key-2"
READY_TIMEOUT_S = 240.0

# Small node counts: the figures do not matter in most service tests, the speed does.
SMALL_NODES = {"approach": 12, "release": 4, "recovery": 12}
# Each worker of a test's service warms up for them (FIREDROP_WARM_UP_NODES): 3 s of a core
# instead of the default request's 9, at every start and every restart after a kill, and
# the tests' first small plan then builds nothing. A test that needs the default warm-up
# passes FIREDROP_WARM_UP_NODES="" (so does FIREDROP_WARM_UP_NODES= in the environment).
WARM_UP_NODES = ",".join(str(SMALL_NODES[stage]) for stage in ("approach", "release", "recovery"))


def small_request(**overrides) -> dict:
    request = {"payload": {"mass_kg": 0.85}, "nodes": dict(SMALL_NODES)}
    request.update(overrides)
    return request


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


class Server:
    """One ``firedrop serve`` subprocess with its own data directory and log file."""

    def __init__(
        self,
        data_dir: Path,
        env: dict[str, str] | None = None,
        host: str = "127.0.0.1",
        port: int | None = None,
        prefix: list[str] | None = None,
        log_name: str = "server.log",
        argv: list[str] | None = None,
    ):
        self.data_dir = data_dir
        self.host = host
        self.port = port or free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.log_path = data_dir.parent / f"{data_dir.name}-{log_name}"
        self.env = {
            "FIREDROP_WARM_UP_NODES": WARM_UP_NODES,
            **os.environ,
            "FIREDROP_DATA_DIR": str(data_dir),
            "FIREDROP_WORKERS": "1",
            "FIREDROP_LOG_LEVEL": "info",
            "PYTHONUNBUFFERED": "1",
            **(env or {}),
        }
        self.prefix = prefix or []
        self.argv = argv
        self.process: subprocess.Popen | None = None

    def start(self) -> Server:
        self._log = open(self.log_path, "ab")
        serve = self.argv or [
            sys.executable,
            "-m",
            "firedrop",
            "serve",
            "--host",
            self.host,
            "--port",
            str(self.port),
        ]
        command = [*self.prefix, *serve]
        self.process = subprocess.Popen(
            command,
            cwd=REPO,
            env=self.env,
            stdout=self._log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        return self

    def log(self) -> str:
        return self.log_path.read_text(errors="replace")

    def wait_healthy(self, timeout_s: float = 60.0) -> None:
        give_up = time.monotonic() + timeout_s
        while time.monotonic() < give_up:
            assert self.process is not None
            if self.process.poll() is not None:
                raise AssertionError(f"server exited with {self.process.returncode}:\n{self.log()}")
            with contextlib.suppress(httpx.HTTPError):
                if httpx.get(self.url + "/healthz", timeout=2).status_code == 200:
                    return
            time.sleep(0.1)
        raise AssertionError(f"server not healthy after {timeout_s} s:\n{self.log()}")

    def wait_ready(self, timeout_s: float = READY_TIMEOUT_S) -> dict:
        self.wait_healthy()
        give_up = time.monotonic() + timeout_s
        while time.monotonic() < give_up:
            with contextlib.suppress(httpx.HTTPError):
                response = httpx.get(self.url + "/readyz", timeout=5)
                if response.status_code == 200:
                    return response.json()
            time.sleep(0.2)
        raise AssertionError(f"server not ready after {timeout_s} s:\n{self.log()}")

    def readiness(self) -> dict:
        body = httpx.get(self.url + "/readyz", timeout=5).json()
        return body if "workers" in body else body["readiness"]

    def wait_workers(self, count: int, timeout_s: float = 240.0) -> dict:
        """The readiness once ``count`` workers are ready again (after a kill, a restart)."""
        give_up = time.monotonic() + timeout_s
        while time.monotonic() < give_up:
            readiness = self.readiness()
            if readiness["workers_ready"] == count:
                return readiness
            time.sleep(0.2)
        raise AssertionError(f"workers did not come back: {self.readiness()}\n{self.log()}")

    def post_plan(self, body: dict, timeout_s: float = 120.0, **params: Any) -> httpx.Response:
        """POST /v1/plans with :data:`API_KEY`; ``params`` are the query (``deadline_s``...)."""
        return httpx.post(
            f"{self.url}/v1/plans",
            json=body,
            params=params,
            headers={"X-API-Key": API_KEY},
            timeout=timeout_s,
        )

    def answer(self, response: httpx.Response, timeout_s: float = 120.0) -> httpx.Response:
        """The final answer to a POST: a 202 is polled at its Location until it is not."""
        give_up = time.monotonic() + timeout_s
        while response.status_code == 202:
            if time.monotonic() > give_up:
                raise AssertionError(f"{response.url} still 202 after {timeout_s} s")
            time.sleep(0.1)
            response = httpx.get(self.url + response.headers["location"], timeout=30)
        return response

    def stop(self, sig: int = signal.SIGTERM, timeout_s: float = 30.0) -> int:
        assert self.process is not None
        if self.process.poll() is None:
            self.process.send_signal(sig)
            try:
                self.process.wait(timeout_s)
            except subprocess.TimeoutExpired:
                os.killpg(self.process.pid, signal.SIGKILL)
                self.process.wait(10)
        self._log.close()
        return self.process.returncode

    def kill(self) -> None:
        """SIGKILL the service process alone, as the OOM killer or a power cut would."""
        assert self.process is not None
        self.process.kill()
        self.process.wait(10)
        self._log.close()

    def children(self) -> list[int]:
        """PIDs of the process group's members other than the service itself."""
        assert self.process is not None
        pgid = self.process.pid
        pids = []
        for entry in Path("/proc").iterdir():
            if not entry.name.isdigit() or int(entry.name) == pgid:
                continue
            with contextlib.suppress(OSError, ProcessLookupError):
                if os.getpgid(int(entry.name)) == pgid:
                    pids.append(int(entry.name))
        return pids

    def worker_pids(self) -> list[int]:
        """PIDs of the solver workers: the service's spawned children (not their helpers)."""
        assert self.process is not None
        pids = []
        for pid in self.children():
            with contextlib.suppress(OSError):
                stat = Path(f"/proc/{pid}/stat").read_text()
                parent = int(stat.rsplit(")", 1)[1].split()[1])
                command = Path(f"/proc/{pid}/cmdline").read_bytes()
                if parent == self.process.pid and b"spawn_main" in command:
                    pids.append(pid)
        return pids

    def busiest_worker(self, sample_s: float = 0.3) -> int:
        """The worker that used the most CPU over ``sample_s`` (the one solving)."""

        def cpu(pid: int) -> int:
            with contextlib.suppress(OSError):
                fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
                return int(fields[11]) + int(fields[12])
            return 0

        pids = self.worker_pids()
        before = {pid: cpu(pid) for pid in pids}
        time.sleep(sample_s)
        return max(pids, key=lambda pid: cpu(pid) - before[pid])

    def cleanup(self) -> None:
        """Leave nothing behind: the service and any worker of its group."""
        if self.process is None:
            return
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(self.process.pid, signal.SIGKILL)
        with contextlib.suppress(Exception):
            self.process.wait(10)
        with contextlib.suppress(Exception):
            self._log.close()


@contextlib.contextmanager
def serving(data_dir: Path, **kwargs: Any) -> Iterator[Server]:
    """A ``Server`` (``kwargs`` as for it) started and ready; cleaned up on leaving."""
    server = Server(data_dir, **kwargs).start()
    try:
        server.wait_ready()
        yield server
    finally:
        server.cleanup()
