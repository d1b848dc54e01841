"""The process pool against the Ray pool: plans/s and latency at 1, 4, 16 and 32 clients.

One run measures both, one after the other, each a real ``firedrop serve`` on
its own port with the same number of workers: first ``FIREDROP_POOL=processes``,
then ``FIREDROP_POOL=ray`` (a local Ray started by the service, or the cluster
at ``--ray-address``). The clients plan bench_service's mix (the paper's drop,
a little wind from anywhere) with the risk off, so the figures are the pools'
and the planner's, not the Monte Carlo's. Prints one table and the ratios Ray /
processes.

    .venv/bin/python -m bench.service.bench_pools [--seconds 8] [--workers 2] [--ray-address H:P]
"""

from __future__ import annotations

import argparse
import os
import random
import signal
import tempfile
from pathlib import Path

import httpx
import numpy as np

from bench.service.bench_service import Run, _request, measure, start


def _request_without_risk(rng: random.Random) -> dict:
    return {**_request(rng), "risk": {"samples": 0}}


def _measure_pool(pool: str, args: argparse.Namespace, tmp: Path) -> list[Run]:
    # No background compile: its minutes of gcc would land in one pool's rows only.
    env = {"FIREDROP_POOL": pool, "FIREDROP_BACKGROUND_COMPILE": "false"}
    if pool == "ray" and args.ray_address:
        env["FIREDROP_RAY_ADDRESS"] = args.ray_address
    process, url = start(args.workers, tmp / pool, env)
    try:
        workers = len(httpx.get(url + "/readyz").json()["workers"])
        # Every worker builds this request's problems before the clock starts.
        measure(url, workers, 3.0, _request_without_risk)
        return [measure(url, n, args.seconds, _request_without_risk) for n in args.clients]
    finally:
        os.killpg(process.pid, signal.SIGTERM)
        process.wait(60)


def _figures(run: Run) -> tuple[float, float, float]:
    """(plans/s, p50 ms, p99 ms) of one run."""
    lat = np.array(run.latencies_s) * 1e3
    if not len(lat):
        return 0.0, 0.0, 0.0
    return len(lat) / run.elapsed_s, float(np.percentile(lat, 50)), float(np.percentile(lat, 99))


def _print(runs: dict[str, list[Run]], args: argparse.Namespace) -> None:
    print(
        f"firedrop pools: {args.workers} workers, {os.cpu_count()} CPUs, bench_service's mix "
        f"with risk off, {args.seconds:g} s per row"
    )
    print()
    print("| clients | pool | plans | plans/s | p50 ms | p99 ms | 503 answers | failed |")
    print("|--------:|------|------:|--------:|-------:|-------:|------------:|-------:|")
    for index, clients in enumerate(args.clients):
        for pool in ("processes", "ray"):
            run = runs[pool][index]
            rate, p50, p99 = _figures(run)
            print(
                f"| {clients:7d} | {pool} | {len(run.latencies_s):5d} | {rate:7.2f} | "
                f"{p50:6.0f} | {p99:6.0f} | {run.rejected:11d} | {run.failed:6d} |"
            )
    print()
    print("| clients | plans/s Ray / processes | p50 Ray / processes | p99 Ray / processes |")
    print("|--------:|------------------------:|--------------------:|--------------------:|")
    for index, clients in enumerate(args.clients):
        ray, local = _figures(runs["ray"][index]), _figures(runs["processes"][index])
        ratios = [r / p if p else float("nan") for r, p in zip(ray, local, strict=True)]
        print(f"| {clients:7d} | {ratios[0]:23.2f} | {ratios[1]:19.2f} | {ratios[2]:19.2f} |")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=8.0, help="per concurrency level")
    parser.add_argument("--workers", type=int, default=2, help="FIREDROP_WORKERS of both")
    parser.add_argument("--clients", type=int, nargs="+", default=[1, 4, 16, 32])
    parser.add_argument("--ray-address", help="a Ray cluster to join (default: a local Ray)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="firedrop-bench-pools-") as tmp:
        runs = {pool: _measure_pool(pool, args, Path(tmp)) for pool in ("processes", "ray")}
    _print(runs, args)
    return 1 if any(run.failed for pool in runs.values() for run in pool) else 0


if __name__ == "__main__":
    raise SystemExit(main())
