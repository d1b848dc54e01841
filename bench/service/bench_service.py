"""Throughput and latency of the planning service at 1, 4 and 16 concurrent clients.

Starts a real ``firedrop serve`` (uvicorn, the worker pool, the real planner,
SQLite in a temporary directory), waits until its workers have built their
solvers, then lets N clients plan the paper's drop over HTTP for a fixed
time each. A client that gets 503 waits as Retry-After says and tries again;
the time it waited counts in its latency, so the figures are what a ground
station sees.

Two tables. The first is the unchanged mix: every request a new wind, so
none repeats. The second is a ground station's mix with repeats
(:class:`RepeatMix`, risk off), run twice in the same service: with
``reuse=false`` (every repeat solved again) and with the store answering
repeats, so the two rows compare on the same machine at the same hour.

    .venv/bin/python -m bench.service.bench_service [--seconds 20] [--workers N]
        [--repeat-share 0.75] [--no-unique] [--store-ceiling]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import random
import re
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

REPO = Path(__file__).resolve().parents[2]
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


OPERATORS = ("ops-north", "ops-south", "viewer")
"""Who repeats a request: each names it in its own way, which changes no plan."""


class RepeatMix:
    """A ground station's requests: new drops, and repeats of recent ones.

    With probability ``repeat_share`` a request repeats one of the ``recent``
    last new requests of any client, byte for byte but for the operator's
    ``name``: several operators of one fire asking for the same drop, a client
    re-sending a request whose answer it lost or timed out on, the viewer
    asking again for a plan it showed. Otherwise it is a new drop of the first
    table's mix (the paper's, a new wind), with the risk estimate off (issue
    22's targets are for plans without it). The share is an assumption, not a
    measurement of real ground stations: the command line sets it.
    """

    def __init__(self, repeat_share: float, recent: int = 8, conventional: bool = True):
        self.repeat_share = repeat_share
        # A new drop's own fields: risk off, and the conventional drop (2-3x a plan's
        # solves) as --no-conventional says.
        self.new_fields: dict = {"risk": {"samples": 0}}
        if not conventional:
            self.new_fields["conventional"] = {"enabled": False}
        self.recent = recent
        self.asked: list[dict] = []
        self.repeats = 0
        self._lock = threading.Lock()

    def __call__(self, rng: random.Random) -> dict:
        with self._lock:
            if self.asked and rng.random() < self.repeat_share:
                body = dict(rng.choice(self.asked[-self.recent :]))
                self.repeats += 1
            else:
                body = {**_request(rng), **self.new_fields}
                self.asked.append(body)
        return {**body, "name": rng.choice(OPERATORS)}


@dataclass
class Run:
    clients: int
    latencies_s: list[float] = field(default_factory=list)
    rejected: int = 0
    failed: int = 0
    elapsed_s: float = 0.0
    reused: int = 0
    """Answers from the store (header Firedrop-Reused-From): no worker solved them."""
    solved: int = 0
    """Plans workers ran during the row (the service's solve count, /metrics)."""


def _post(http: httpx.Client, body: dict, params: dict, run: Run, lock: threading.Lock):
    """One plan, re-sent after each 503 as Retry-After says."""
    while True:
        response = http.post("/v1/plans", json=body, params=params)
        if response.status_code != 503:
            return response
        with lock:
            run.rejected += 1
        time.sleep(float(response.headers.get("retry-after", 1)))


def _client(
    url: str,
    seconds: float,
    run: Run,
    lock: threading.Lock,
    seed: int,
    request: Any = _request,
    params: dict | None = None,
) -> None:
    rng = random.Random(seed)
    stop = time.monotonic() + seconds
    with httpx.Client(base_url=url, headers={"X-API-Key": KEY}, timeout=120) as http:
        while time.monotonic() < stop:
            started = time.perf_counter()
            response = _post(http, request(rng), params or {}, run, lock)
            with lock:
                if response.status_code == 201:
                    run.latencies_s.append(time.perf_counter() - started)
                    run.reused += "firedrop-reused-from" in response.headers
                else:
                    run.failed += 1


def solve_count(url: str) -> int:
    """Plans the service's workers have run (its solve histogram's count)."""
    # A long timeout: on a machine far past its cores a scrape can wait for the thread pool.
    text = httpx.get(url + "/metrics", timeout=120).text
    found = re.search(r'^firedrop_solve_duration_seconds_count\{kind="plan"\} (\S+)$', text, re.M)
    return int(float(found.group(1))) if found else 0


def measure(
    url: str,
    clients: int,
    seconds: float,
    request: Any = _request,
    params: dict | None = None,
    seed_base: int = 0,
) -> Run:
    """``clients`` threads planning ``request(rng)`` bodies for ``seconds``."""
    run, lock = Run(clients), threading.Lock()
    threads = [
        threading.Thread(
            target=_client,
            args=(url, seconds, run, lock, seed_base + 1000 * clients + i, request, params),
        )
        for i in range(clients)
    ]
    solved = solve_count(url)
    started = time.perf_counter()
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    run.elapsed_s = time.perf_counter() - started
    run.solved = solve_count(url) - solved
    return run


def start(
    workers: int | None, data_dir: Path, extra_env: dict[str, str] | None = None
) -> tuple[subprocess.Popen, str]:
    """A ``firedrop serve`` on a free port, once ready: (its process, its URL)."""
    port = _free_port()
    # No background compile: its gcc would take a core from the plans measured.
    env = {
        **os.environ,
        "FIREDROP_DATA_DIR": str(data_dir),
        "FIREDROP_API_KEYS": KEY,
        "FIREDROP_LOG_LEVEL": "warning",
        "FIREDROP_BACKGROUND_COMPILE": "false",
        **(extra_env or {}),
    }
    if workers:
        env["FIREDROP_WORKERS"] = str(workers)
    process = subprocess.Popen(
        [sys.executable, "-m", "firedrop", "serve", "--port", str(port)],
        cwd=REPO,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    url = f"http://127.0.0.1:{port}"
    give_up = time.monotonic() + 300
    while time.monotonic() < give_up:
        if process.poll() is not None:
            said = process.stderr.read().decode() if process.stderr else ""
            raise SystemExit(f"the service exited: {said}")
        with contextlib.suppress(httpx.HTTPError):
            if httpx.get(url + "/readyz", timeout=2).status_code == 200:
                return process, url
        time.sleep(0.2)
    raise SystemExit("the service did not become ready within 300 s")


def _figures(run: Run) -> tuple[float, float, float]:
    """plans/s, p50 ms, p99 ms."""
    lat = np.array(run.latencies_s) * 1e3
    p50, p99 = (np.percentile(lat, 50), np.percentile(lat, 99)) if len(lat) else (0.0, 0.0)
    return len(lat) / run.elapsed_s, float(p50), float(p99)


def _print_unique(runs: list[Run]) -> None:
    print("| clients | plans | plans/s | p50 ms | p99 ms | 503 answers | failed |")
    print("|--------:|------:|--------:|-------:|-------:|------------:|-------:|")
    for run in runs:
        rate, p50, p99 = _figures(run)
        print(
            f"| {run.clients:7d} | {len(run.latencies_s):5d} | {rate:7.2f} | "
            f"{p50:6.0f} | {p99:6.0f} | {run.rejected:11d} | {run.failed:6d} |"
        )


def _print_repeats(off: list[Run], on: list[Run], mixes: dict[str, RepeatMix]) -> None:
    print(
        "| reuse | clients | plans | repeats | from store | solved | plans/s | p50 ms "
        "| p99 ms | 503 | failed |"
    )
    print(
        "|:------|--------:|------:|--------:|-----------:|-------:|--------:|-------:"
        "|-------:|----:|-------:|"
    )
    for label, runs in (("off", off), ("on", on)):
        for run in runs:
            rate, p50, p99 = _figures(run)
            repeats = mixes[f"{label}{run.clients}"].repeats
            print(
                f"| {label:5s} | {run.clients:7d} | {len(run.latencies_s):5d} | {repeats:7d} | "
                f"{run.reused:10d} | {run.solved:6d} | {rate:7.2f} | {p50:6.0f} | {p99:6.0f} "
                f"| {run.rejected:3d} | {run.failed:6d} |"
            )
    print()
    print(
        "on / off, same run: "
        + "; ".join(
            f"{a.clients} clients {_figures(b)[0] / max(_figures(a)[0], 1e-9):.2f}x plans/s, "
            f"p99 {_figures(b)[2] / max(_figures(a)[2], 1e-9):.2f}x"
            for a, b in zip(off, on, strict=True)
        )
    )


def _measure_all(url: str, args: argparse.Namespace, workers: int):
    """The unchanged mix's rows, then the repeat mix with reuse off and on."""
    # Build the solvers of this request's shape in every worker before timing.
    measure(url, workers, 3.0)
    unique = [] if args.no_unique else [measure(url, c, args.seconds) for c in args.clients]
    mixes: dict[str, RepeatMix] = {}
    rows: dict[str, list[Run]] = {"off": [], "on": []}
    for label, params, seed_base in (("off", {"reuse": "false"}, 100), ("on", {}, 500)):
        for clients in args.clients:
            # Each row its own new drops (another seed): no row answers another's repeats.
            mix = RepeatMix(args.repeat_share, conventional=not args.no_conventional)
            mixes[f"{label}{clients}"] = mix
            rows[label].append(measure(url, clients, args.seconds, mix, params, seed_base))
    return unique, rows["off"], rows["on"], mixes


def store_ceiling(url: str, clients: list[int], seconds: float) -> list[Run]:
    """Rows where every request repeats one plan stored first: the store path alone.

    The plan is solved once with the longest deadline the service takes, so that a
    loaded machine still finishes it inside its deadline (only such plans are reused).
    """
    body = {**_request(random.Random(7)), "risk": {"samples": 0}}
    first = httpx.post(
        url + "/v1/plans",
        json=body,
        params={"deadline_s": 30},
        headers={"X-API-Key": KEY},
        timeout=300,
    )
    if first.status_code != 201:
        raise SystemExit(f"the plan to repeat was not made: {first.status_code} {first.text[:300]}")
    return [
        measure(url, c, seconds, lambda rng: {**body, "name": rng.choice(OPERATORS)})
        for c in clients
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="per concurrency level")
    parser.add_argument("--workers", type=int, help="FIREDROP_WORKERS (default: the machine's)")
    parser.add_argument("--clients", type=int, nargs="+", default=[1, 4, 16])
    parser.add_argument(
        "--repeat-share",
        type=float,
        default=0.75,
        help="the second table's share of repeated requests",
    )
    parser.add_argument(
        "--store-ceiling",
        action="store_true",
        help="only rows where every request repeats one stored plan",
    )
    parser.add_argument(
        "--no-conventional",
        action="store_true",
        help="the repeat mix's new drops with no conventional drop",
    )
    parser.add_argument(
        "--no-unique",
        action="store_true",
        help="leave out the first table (every request a new wind)",
    )
    args = parser.parse_args(argv)

    with tempfile.TemporaryDirectory(prefix="firedrop-bench-") as tmp:
        process, url = start(args.workers, Path(tmp) / "data")
        try:
            workers = httpx.get(url + "/readyz").json()["workers"]
            if args.store_ceiling:
                ceiling = store_ceiling(url, args.clients, args.seconds)
            else:
                unique, off, on, mixes = _measure_all(url, args, len(workers))
        finally:
            os.killpg(process.pid, signal.SIGTERM)
            try:
                process.wait(30)
            except subprocess.TimeoutExpired:  # Its group must not outlive the bench.
                os.killpg(process.pid, signal.SIGKILL)
                process.wait(10)

    print(
        f"firedrop service: {len(workers)} workers, {os.cpu_count()} CPUs, "
        f"paper scenario (40/10/40 nodes, free heading), {args.seconds:g} s per row"
    )
    print()
    if args.store_ceiling:
        print("Every request a repeat of one stored plan (risk off), answered from the store:")
        print()
        _print_unique(ceiling)
        return 1 if any(run.failed for run in ceiling) else 0
    if unique:
        print("Every request a new wind (none repeats; risk estimate on, its default):")
        print()
        _print_unique(unique)
        print()
    conventional = "conventional drop off" if args.no_conventional else "conventional drop on"
    print(
        f"A ground station's mix, risk off, {conventional}: {args.repeat_share:.0%} of "
        "requests repeat one of the 8 latest new ones (another operator's name); "
        "reuse off = ?reuse=false:"
    )
    print()
    _print_repeats(off, on, mixes)
    runs = [*unique, *off, *on]
    return 1 if any(run.failed for run in runs) else 0


if __name__ == "__main__":
    raise SystemExit(main())
