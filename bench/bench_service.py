"""Throughput and latency of the planning service at 1, 4 and 16 concurrent clients.

Starts a real ``firedrop serve`` (uvicorn, the worker pool, the real planner,
SQLite in a temporary directory), waits until its workers have built their
solvers, then lets N clients plan the paper's drop over HTTP for a fixed
time each. A client that gets 503 waits as Retry-After says and tries again;
the time it waited counts in its latency, so the figures are what a ground
station sees. Prints one table.

    .venv/bin/python -m bench.bench_service [--seconds 20] [--workers N]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import random
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import httpx
import numpy as np

REPO = Path(__file__).resolve().parents[1]
KEY = "bench-key"


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _request(rng: random.Random) -> dict:
    """The paper's experiment with a little wind from anywhere: default node counts."""
    return {
        "payload": {"mass_kg": 0.85},
        "environment": {
            "wind": {"speed_mps": rng.uniform(0.0, 3.0), "from_bearing_deg": rng.uniform(0, 360)}
        },
    }


@dataclass
class Run:
    clients: int
    latencies_s: list[float] = field(default_factory=list)
    rejected: int = 0
    failed: int = 0
    elapsed_s: float = 0.0


def _client(
    url: str, seconds: float, run: Run, lock: threading.Lock, seed: int, request: Any = _request
) -> None:
    rng = random.Random(seed)
    stop = time.monotonic() + seconds
    with httpx.Client(base_url=url, headers={"X-API-Key": KEY}, timeout=120) as http:
        while time.monotonic() < stop:
            started = time.perf_counter()
            body = request(rng)
            while True:
                response = http.post("/v1/plans", json=body)
                if response.status_code != 503:
                    break
                with lock:
                    run.rejected += 1
                time.sleep(float(response.headers.get("retry-after", 1)))
            with lock:
                if response.status_code == 201:
                    run.latencies_s.append(time.perf_counter() - started)
                else:
                    run.failed += 1


def measure(url: str, clients: int, seconds: float, request: Any = _request) -> Run:
    """``clients`` threads planning ``request(rng)`` bodies for ``seconds``."""
    run, lock = Run(clients), threading.Lock()
    threads = [
        threading.Thread(
            target=_client, args=(url, seconds, run, lock, 1000 * clients + i, request)
        )
        for i in range(clients)
    ]
    started = time.perf_counter()
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    run.elapsed_s = time.perf_counter() - started
    return run


def start(
    workers: int | None, data_dir: Path, extra_env: dict[str, str] | None = None
) -> tuple[subprocess.Popen, str]:
    """A ``firedrop serve`` on a free port, once ready: (its process, its URL)."""
    port = _free_port()
    # No background compile: its gcc would take a core from the plans measured.
    env = {**os.environ, "FIREDROP_DATA_DIR": str(data_dir), "FIREDROP_API_KEYS": KEY,
           "FIREDROP_LOG_LEVEL": "warning", "FIREDROP_BACKGROUND_COMPILE": "false",
           **(extra_env or {})}  # fmt: skip
    if workers:
        env["FIREDROP_WORKERS"] = str(workers)
    process = subprocess.Popen(
        [sys.executable, "-m", "firedrop", "serve", "--port", str(port)],
        cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
        start_new_session=True,
    )  # fmt: skip
    url = f"http://127.0.0.1:{port}"
    give_up = time.monotonic() + 300
    while time.monotonic() < give_up:
        if process.poll() is not None:
            raise SystemExit(f"the service exited: {process.stderr.read().decode()}")
        with contextlib.suppress(httpx.HTTPError):
            if httpx.get(url + "/readyz", timeout=2).status_code == 200:
                return process, url
        time.sleep(0.2)
    raise SystemExit("the service did not become ready within 300 s")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="per concurrency level")
    parser.add_argument("--workers", type=int, help="FIREDROP_WORKERS (default: the machine's)")
    parser.add_argument("--clients", type=int, nargs="+", default=[1, 4, 16])
    args = parser.parse_args(argv)

    with tempfile.TemporaryDirectory(prefix="firedrop-bench-") as tmp:
        process, url = start(args.workers, Path(tmp) / "data")
        try:
            workers = httpx.get(url + "/readyz").json()["workers"]
            # Build the solvers of this request's shape in every worker before timing.
            measure(url, len(workers), 3.0)
            runs = [measure(url, clients, args.seconds) for clients in args.clients]
        finally:
            os.killpg(process.pid, signal.SIGTERM)
            process.wait(30)

    print(f"firedrop service: {len(workers)} workers, {os.cpu_count()} CPUs, "
          f"paper scenario (40/10/40 nodes, free heading), {args.seconds:g} s per row")  # fmt: skip
    print()
    print("| clients | plans | plans/s | p50 ms | p99 ms | 503 answers | failed |")
    print("|--------:|------:|--------:|-------:|-------:|------------:|-------:|")
    for run in runs:
        lat = np.array(run.latencies_s) * 1e3
        p50, p99 = (np.percentile(lat, 50), np.percentile(lat, 99)) if len(lat) else (0, 0)
        print(f"| {run.clients:7d} | {len(lat):5d} | {len(lat) / run.elapsed_s:7.2f} | "
              f"{p50:6.0f} | {p99:6.0f} | {run.rejected:11d} | {run.failed:6d} |")  # fmt: skip
    return 1 if any(run.failed for run in runs) else 0


if __name__ == "__main__":
    raise SystemExit(main())
