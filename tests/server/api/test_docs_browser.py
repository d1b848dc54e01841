"""/docs and /redoc in a real browser with no internet: the assets ship with the package.

A real ``firedrop serve`` process, Debian's Chromium, and every request that
leaves the loopback aborted (and recorded). Both pages must render every
operation of the OpenAPI document without one such request.

No skips: without /usr/bin/chromium this fails and says how to fix it.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from urllib.parse import urlsplit

import httpx
import pytest
from playwright.sync_api import Browser, Page, Route, sync_playwright

pytestmark = [pytest.mark.browser, pytest.mark.slow]

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
LOOPBACK = {"127.0.0.1", "localhost", "[::1]", "::1"}
REDOC_BADGE = "https://cdn.redoc.ly/redoc/logo-mini.svg"
"""The "API docs by Redocly" logo, hard-wired in redoc.standalone.js: the one request
ReDoc makes off the machine. Aborted, the sidebar's footer shows no logo; nothing else."""


@pytest.fixture(scope="module")
def browser() -> Iterator[Browser]:
    if not CHROMIUM.exists():
        pytest.fail("needs Debian's Chromium at /usr/bin/chromium: run `make browser` (root)")
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        yield browser
        browser.close()


@pytest.fixture
def docs_server(service):
    """The session's shared service: its pages are the same as a fresh one's, and each test
    starting its own cost a worker's warm-up it never used."""
    return service


def offline_page(browser: Browser) -> tuple[Page, list[str]]:
    """A page whose requests off the loopback are aborted; the list collects their URLs."""
    blocked: list[str] = []
    page = browser.new_page()

    def only_loopback(route: Route) -> None:
        url = route.request.url
        if urlsplit(url).scheme in ("data", "blob") or urlsplit(url).hostname in LOOPBACK:
            route.continue_()
        else:
            blocked.append(url)
            route.abort()

    page.route("**/*", only_loopback)
    return page, blocked


def operations(base_url: str) -> set[tuple[str, str]]:
    """(METHOD, path) of every operation the service documents."""
    document = httpx.get(base_url + "/openapi.json", timeout=10).json()
    return {(m.upper(), path) for path, ops in document["paths"].items() for m in ops}


def test_swagger_ui_renders_every_operation_offline(docs_server, browser):
    page, blocked = offline_page(browser)
    page.goto(docs_server.url + "/docs")
    page.wait_for_selector(".opblock", timeout=30_000)
    rendered = {
        (
            block.locator(".opblock-summary-method").inner_text().strip(),
            block.locator(".opblock-summary-path").get_attribute("data-path"),
        )
        for block in page.locator(".opblock").all()
    }
    assert rendered == operations(docs_server.url)
    assert blocked == []
    page.close()


def test_redoc_renders_every_operation_offline(docs_server, browser):
    page, blocked = offline_page(browser)
    page.goto(docs_server.url + "/redoc")
    page.wait_for_selector("[data-section-id^='operation/']", timeout=30_000)
    sections = page.locator("[data-section-id^='operation/']").count()
    assert sections == len(operations(docs_server.url))
    # ReDoc shows each operation's method and path in its right-hand panel.
    text = page.inner_text("body")
    assert "/v1/plans/{plan_id}/trajectory" in text
    assert set(blocked) <= {REDOC_BADGE}
    page.close()
