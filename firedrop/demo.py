"""``firedrop demo``: the service and the viewer as two processes, one banner when both are up.

The banner (the two URLs README promises) is printed once, after the
service's workers have built their solvers (``/readyz`` answers 200), the viewer
answers, and each worker has planned the viewer's default request once
(:func:`warm_up`): a worker's first plan builds what its start-up does not (the
conventional drop's free-heading problem, the solvers' variants), seconds the
operator's first plan should not wait. The first of those plans is the viewer's
default request itself, so pressing Plan with every control at its default is
answered from the store. Ctrl-C (or SIGTERM) stops both.
"""

from __future__ import annotations

import argparse
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import httpx

from firedrop.client import FiredropClient, PlanningError

READY_TIMEOUT_S = 300.0
"""How long the demo waits for both before it says which one is not up (cold solvers: ~1 min)."""


WARM_UP_REQUEST = {
    "name": "demo warm-up",
    "payload": {"mass_kg": 0.85},
    "risk": {"sample_flights": 8},
}
"""The viewer's default request: what its Plan button sends with every control at its
default (the schema's defaults, and the eight sampled flights the viewer draws)."""
WARM_UP_DEADLINE_S = 30.0
"""The service's longest deadline (the default FIREDROP_MAX_DEADLINE_S): a cold worker's
plan then carries everything asked, so the store answers the viewer's default request with
it (a plan that left its Monte Carlo out for want of time is never reused)."""
WARM_UP_TIMEOUT_S = 180.0


def warm_up_request(k: int) -> dict:
    """The ``k``-th worker's warm-up: the viewer's default request, in a wind of ``k`` x
    0.5 m/s (so no two are the same request, and each takes a worker of its own)."""
    if k == 0:
        return dict(WARM_UP_REQUEST)
    wind = {"speed_mps": 0.5 * k, "from_bearing_deg": 0.0}
    return {**WARM_UP_REQUEST, "environment": {"wind": wind}}


def warm_up(service_url: str) -> str | None:
    """Plan the viewer's default request once per solver worker, all at once; None when
    every one answered, else why not (the demo goes on: the plans only warm the workers)."""
    try:
        workers = len(httpx.get(f"{service_url}/readyz", timeout=5).json()["workers"])
    except (httpx.HTTPError, ValueError, KeyError) as exc:
        return f"no worker count from /readyz: {exc}"

    def plan(k: int) -> str:
        # The client polls past a 202: a loaded machine queues the plans a while.
        with FiredropClient(service_url, timeout=WARM_UP_TIMEOUT_S) as client:
            return client.plan(warm_up_request(k), deadline_s=WARM_UP_DEADLINE_S).status

    try:
        with ThreadPoolExecutor(max(workers, 1)) as pool:
            statuses = list(pool.map(plan, range(max(workers, 1))))
    except PlanningError as exc:
        return f"a warm-up plan failed: {exc}"
    return None if all(s == "optimal" for s in statuses) else f"warm-up plans {statuses}"


def _up(url: str) -> bool:
    try:
        return httpx.get(url, timeout=2.0).status_code == 200
    except httpx.HTTPError:
        return False


def wait_until_up(procs: list[subprocess.Popen], urls: list[str], timeout_s: float) -> str | None:
    """None once every URL answers 200; else why not (a process died, or the time ran out)."""
    give_up = time.monotonic() + timeout_s
    pending = list(urls)
    while pending:
        if any(p.poll() is not None for p in procs):
            return "a process exited before it was ready (its log is above)"
        if time.monotonic() > give_up:
            return f"not ready after {timeout_s:.0f} s: {', '.join(pending)}"
        pending = [url for url in pending if not _up(url)]
        if pending:
            time.sleep(0.5)
    return None


def _stop_all(procs: list[subprocess.Popen]) -> None:
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    for p in procs:
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            p.kill()


def run(args: argparse.Namespace) -> int:
    """Start both, print the banner when both are up, stop both on Ctrl-C; the exit code."""

    def stop(signum: int, _frame: object) -> None:
        raise KeyboardInterrupt

    # Explicit handlers: a shell starts background jobs with SIGINT ignored, and
    # Python then never raises KeyboardInterrupt on Ctrl-C.
    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)
    exe = [sys.executable, "-m", "firedrop"]
    service_url = f"http://127.0.0.1:{args.port}"
    viewer_url = f"http://127.0.0.1:{args.viewer_port}"
    procs = [
        subprocess.Popen([*exe, "serve", "--host", "127.0.0.1", "--port", str(args.port)]),
        subprocess.Popen(
            [sys.executable, "-m", "viewer", "--server", service_url]
            + ["--port", str(args.viewer_port), "--no-banner"]
        ),
    ]
    try:
        why = wait_until_up(procs, [service_url + "/readyz", viewer_url], READY_TIMEOUT_S)
        if not why:
            print(
                "firedrop demo: warming the solver workers with the viewer's default request",
                file=sys.stderr,
                flush=True,
            )
            cold = warm_up(service_url)
            if cold:
                print(f"firedrop demo: {cold}; the first plans may be slower", file=sys.stderr)
        if why:
            print(f"firedrop demo: {why}", file=sys.stderr, flush=True)
        else:
            print(f"firedrop service: {service_url}/docs     (REST API, OpenAPI docs)", flush=True)
            print(f"firedrop viewer:  {viewer_url}          (operator viewer)", flush=True)
            print("Ctrl-C stops both.", flush=True)
            while all(p.poll() is None for p in procs):
                time.sleep(0.5)
    except KeyboardInterrupt:
        pass
    finally:
        _stop_all(procs)
    codes = [p.returncode for p in procs]
    return 0 if all(c in (0, -signal.SIGINT, 130) for c in codes) else 1
