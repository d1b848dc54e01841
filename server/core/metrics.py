"""Prometheus metrics of one service: requests, solves, queue, plans, worker restarts.

Each app gets its own registry, so tests can build several apps in one
process without the metrics colliding.
"""

from __future__ import annotations

from collections.abc import Callable

from prometheus_client import CollectorRegistry, Counter, Gauge, Histogram

_SECONDS = (0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0, 60.0)


class Metrics:
    """The service's instruments; ``registry`` is what ``/metrics`` exposes."""

    def __init__(self) -> None:
        self.registry = CollectorRegistry()
        self.requests = Counter(
            "firedrop_http_requests",
            "HTTP requests answered, by route template and status",
            ["method", "route", "status"],
            registry=self.registry,
        )
        self.request_seconds = Histogram(
            "firedrop_http_request_duration_seconds",
            "Time to answer an HTTP request",
            ["method", "route"],
            buckets=_SECONDS,
            registry=self.registry,
        )
        self.solve_seconds = Histogram(
            "firedrop_solve_duration_seconds",
            "Time a worker spent on one plan or re-plan",
            ["kind"],
            buckets=_SECONDS,
            registry=self.registry,
        )
        self.queue_wait_seconds = Histogram(
            "firedrop_queue_wait_seconds",
            "Time a plan waited for a free worker",
            buckets=_SECONDS,
            registry=self.registry,
        )
        self.plans = Counter(
            "firedrop_plans",
            "Plans stored, by status (optimal, infeasible, solver_failed)",
            ["status"],
            registry=self.registry,
        )
        self.reused = Counter(
            "firedrop_plans_reused",
            "Plan requests answered from the store with the solve of an identical request "
            "(no worker ran them)",
            registry=self.registry,
        )
        self.failures = Counter(
            "firedrop_plan_failures",
            "Plan requests that produced no plan, by reason",
            ["reason"],
            registry=self.registry,
        )
        self.rejected = Counter(
            "firedrop_queue_rejections",
            "Plan requests refused with 503 because the queue was full",
            registry=self.registry,
        )
        self.worker_restarts = Counter(
            "firedrop_worker_restarts",
            "Solver workers replaced, by reason (crashed, deadline, start_failed)",
            ["reason"],
            registry=self.registry,
        )
        self.queue_depth = Gauge(
            "firedrop_queue_depth", "Plans waiting for a worker", registry=self.registry
        )
        self.workers_ready = Gauge(
            "firedrop_workers_ready", "Workers with their solvers built", registry=self.registry
        )

    def watch(self, queue_depth: Callable[[], float], workers_ready: Callable[[], float]) -> None:
        """Read the gauges from the pool at scrape time, so they are never stale."""
        self.queue_depth.set_function(queue_depth)
        self.workers_ready.set_function(workers_ready)
