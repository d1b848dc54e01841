"""Which solver pool a service starts, from its settings."""

from __future__ import annotations

from collections.abc import Callable

from server.core.config import Settings
from server.pool.base import SolverPool


def make_pool(settings: Settings, on_restart: Callable[[str], None]) -> SolverPool:
    """Local worker processes (``ProcessPool``), or Ray actors (``RayPool``) with
    ``FIREDROP_POOL=ray``; either way ``FIREDROP_WORKERS`` of them."""
    if settings.pool == "ray":
        from server.pool.ray_pool import RayPool

        return RayPool(
            size=settings.worker_count,
            queue_limit=settings.queue_capacity,
            kill_grace_s=settings.kill_grace_s,
            on_restart=on_restart,
            address=settings.ray_address,
        )
    from server.pool.processes import ProcessPool

    return ProcessPool(
        size=settings.worker_count,
        queue_limit=settings.queue_capacity,
        kill_grace_s=settings.kill_grace_s,
        on_restart=on_restart,
    )
