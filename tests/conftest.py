"""Suite-wide rules and the service fixtures every test folder shares.

Rules: a skipped test fails under CI=true; services start no background compile.
Fixtures on tests/service_harness.py: ``service``, one real server shared by the
whole session (two workers, API keys on), with ``client`` and ``http`` on it;
``make_server``, extra servers for tests that break one on purpose. When a test of the
session uses ``service``, it is started at the end of collection (tests/early_service.py).
"""

import os
from collections.abc import Iterator

import httpx
import pytest
from early_service import KernelWarmUp
from service_harness import API_KEY, OTHER_KEY, Server

IN_CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")

# Every service the suite starts would otherwise spend minutes of gcc on the
# solver libraries (server/background_compile.py); its own tests turn it on.
os.environ["FIREDROP_BACKGROUND_COMPILE"] = "false"
# Nor do they answer repeats from the store: most tests need the pool to solve what they
# send (a kill mid-solve, a busy worker's 503); the reuse tests turn it on.
os.environ["FIREDROP_PLAN_REUSE"] = "false"


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    if IN_CI and report.skipped and not hasattr(report, "wasxfail"):
        report.outcome = "failed"
        report.longrepr = f"skipped under CI=true, which must run every test: {report.longrepr}"


# Hypothesis: random in development; in CI a fixed sequence, so a landing does
# not hinge on the draw (a failure found locally is still reproducible).
try:
    from hypothesis import settings

    settings.register_profile("ci", derandomize=True, deadline=None, print_blob=True)
    settings.register_profile("dev", deadline=None, print_blob=True)
    settings.load_profile("ci" if IN_CI else "dev")
except ImportError:  # pragma: no cover - hypothesis is a test dependency
    pass


SPLIT_MODULES = {"tests/viewer/test_viewer_browser.py": 2}
"""Modules whose tests are dealt out to this many xdist groups: the browser tests take a
minute each, and on one worker they were the suite's critical path (each group starts
its own module fixtures: a service, a viewer and a browser)."""


def pytest_collection_modifyitems(config, items):
    """Under pytest-xdist (``-n``), a module's tests stay on one worker (their module
    fixtures: browsers, services), but for :data:`SPLIT_MODULES`, and every Ray test
    shares one worker, because ``ray stop --force`` ends every Ray process on the machine."""
    dealt: dict[str, int] = {}
    for item in items:
        module = item.nodeid.split("::", 1)[0]
        group = "ray" if module.startswith("tests/ray/") else module
        if module in SPLIT_MODULES:
            dealt[module] = dealt.get(module, -1) + 1
            group = f"{module}#{dealt[module] % SPLIT_MODULES[module]}"
        item.add_marker(pytest.mark.xdist_group(group))


@pytest.fixture
def make_server(tmp_path) -> Iterator:
    """Factory of extra servers for one test; all of them are cleaned up after it."""
    started: list[Server] = []

    def make(name: str = "data", **kwargs) -> Server:
        server = Server(tmp_path / name, **kwargs)
        started.append(server)
        return server

    yield make
    for server in started:
        server.cleanup()


SERVICE_ENV = {
    "FIREDROP_WORKERS": "2",
    "FIREDROP_API_KEYS": f"{API_KEY},{OTHER_KEY}",
    "FIREDROP_QUEUE_LIMIT": "6",
    "FIREDROP_MAX_DEADLINE_S": "10",
    "FIREDROP_KILL_GRACE_S": "3",
    "FIREDROP_MAX_NODES_TOTAL": "120",
    "FIREDROP_LOG_LEVEL": "warning",
}
"""The shared server's settings: two workers, API keys, short deadlines for quick tests."""

_EARLY: dict[str, object] = {}


def pytest_configure(config):
    """Compile numba's kernels in a child while the suite is collected
    (tests/early_service.py)."""
    if not config.option.collectonly:
        _EARLY["kernels"] = KernelWarmUp()


def pytest_collection_finish(session):
    """When a selected test will use ``service``, wait for the kernels and start it now:
    its workers' warm-up then overlaps the tests before that one."""
    kernels = _EARLY.pop("kernels", None)
    if not isinstance(kernels, KernelWarmUp):
        return
    if not any("service" in getattr(item, "fixturenames", ()) for item in session.items):
        kernels.stop()
        return
    data_dir = session.config._tmp_path_factory.mktemp("service") / "data"
    (data_dir.parent / "warm-kernels.log").write_text(kernels.wait())
    _EARLY["service"] = Server(data_dir, env=SERVICE_ENV).start()


def pytest_sessionfinish(session):
    kernels, server = _EARLY.pop("kernels", None), _EARLY.pop("service", None)
    if isinstance(kernels, KernelWarmUp):
        kernels.stop()
    if isinstance(server, Server):
        server.cleanup()


@pytest.fixture(scope="session")
def service() -> Iterator[Server]:
    """The shared server (:data:`SERVICE_ENV`), started at the end of collection."""
    server = _EARLY.get("service")
    assert isinstance(server, Server), "the shared service is started by pytest_collection_finish"
    server.wait_ready()
    yield server


@pytest.fixture
def client(service) -> Iterator:
    from firedrop.client import FiredropClient

    with FiredropClient(service.url, api_key=API_KEY, timeout=60) as c:
        yield c


@pytest.fixture
def http(service) -> Iterator[httpx.Client]:
    """Raw HTTP to the shared server, with a valid key."""
    with httpx.Client(base_url=service.url, headers={"X-API-Key": API_KEY}, timeout=60) as c:
        yield c
