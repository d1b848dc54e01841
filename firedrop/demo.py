"""``firedrop demo``: the service and the viewer as two processes, one banner when both are up.

The banner (the two URLs README promises) is printed once, after the
service's workers have built their solvers (``/readyz`` answers 200) and the
viewer answers; Ctrl-C (or SIGTERM) stops both.
"""

from __future__ import annotations

import argparse
import signal
import subprocess
import sys
import time

import httpx

READY_TIMEOUT_S = 300.0
"""How long the demo waits for both before it says which one is not up (cold solvers: ~1 min)."""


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
