"""Fixtures of the tests that run on Ray: one real loopback cluster for the whole session.

Ray takes seconds to start, so every test here shares ``ray_cluster``; it is
stopped (``ray stop``) when the session ends, whatever happened. The services on
it are the suite's (tests/service_harness.py, tests/conftest.py).
"""

from __future__ import annotations

import pytest
from cluster import RayCluster


@pytest.fixture(scope="session")
def ray_cluster():
    cluster = RayCluster()
    try:
        cluster.start()
        yield cluster
    finally:
        cluster.stop()
