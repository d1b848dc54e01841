"""Fixtures of the tests that run on Ray: one real loopback cluster for the whole session.

Ray takes seconds to start, so every test here shares ``ray_cluster``; it is
stopped (``ray stop``) when the session ends, whatever happened.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

# The service tests' harness (a real ``firedrop serve`` on a free port).
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "server"))

from cluster import RayCluster  # noqa: E402


@pytest.fixture(scope="session")
def ray_cluster():
    cluster = RayCluster()
    try:
        cluster.start()
        yield cluster
    finally:
        cluster.stop()
