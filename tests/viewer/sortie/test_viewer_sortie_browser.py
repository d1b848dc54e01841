"""A sortie in a real browser against the real service (the suite's shared ``service``).

The viewer runs as ``firedrop view`` on a free port; headless Chromium (Debian's, never a
downloaded one) loads examples/sortie.json (three drops, two vehicles) with small node
counts and risk off through *Load sortie*, watches its progress, and checks what the page
shows against the sortie the API returns: the fire line, the numbered drops and the routes
in the browser's scene tree and on the canvas, the timeline chart, the rate in words; then
opens a drop in the plan view. Without /usr/bin/chromium it fails, it never skips.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from playwright.sync_api import Browser, Page, sync_playwright
from service_harness import API_KEY, SMALL_NODES
from test_viewer_browser import (
    CHROMIUM,
    CHROMIUM_ARGS,
    SCREENSHOTS,
    VIEWPORT,
    colour_pixels,
    dismiss_notifications,
    free_port,
    plan_button,
    scene_canvas,
    stop,
    wait_for,
    wait_for_summary_of_a_new_plan,
)

import schemas
from viewer.geometry.sortie import LINE_COLOR, vehicle_color
from viewer.text import sortie as words

pytestmark = [pytest.mark.browser, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[3]
EXAMPLE = REPO / "examples" / "sortie.json"
SCENE_JS = """() => {
    const state = window.__viserSceneTree.getState();
    return Object.fromEntries(Object.entries(state)
        .filter(([name]) => name.startsWith('/sortie') || name.startsWith('/plans'))
        .map(([name, node]) => [name, {type: node.message?.type ?? null,
                                       text: node.message?.props?.text ?? null}]));
}"""
"""The scene nodes the browser holds under /sortie and /plans, with the labels' texts."""
UPLOT_TITLES_JS = """() => Object.values(window.__viserTestpoints?.uplots ?? {}).map(({chart}) => ({
    title: chart.root.querySelector('.u-title')?.textContent ?? '',
    labels: chart.series.map((s) => s.label),
    finite: chart.data.map((c) => Array.from(c).filter(Number.isFinite).length),
}))"""


@pytest.fixture(scope="module")
def viewer_url(service, tmp_path_factory) -> Iterator[str]:
    """``firedrop view`` on the shared service, with its API key."""
    port = free_port()
    log = tmp_path_factory.mktemp("firedrop-sortie-view") / "view.log"
    process = subprocess.Popen(
        [sys.executable, "-m", "firedrop", "view", "--server", service.url, "--port", str(port)],
        cwd=REPO,
        env={**os.environ, "FIREDROP_API_KEY": API_KEY},
        stdout=log.open("w"),
        stderr=subprocess.STDOUT,
    )
    url = f"http://127.0.0.1:{port}"
    try:
        wait_for(url, process, log, 60.0, "firedrop view")
        yield url
    finally:
        assert stop(process) == 0


@pytest.fixture(scope="module")
def browser() -> Iterator[Browser]:
    assert CHROMIUM.exists(), f"{CHROMIUM} is missing: install Debian's chromium (make browser)"
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        yield browser
        browser.close()


def sortie_file(tmp_path: Path) -> Path:
    """examples/sortie.json with small problems (risk is off there already)."""
    request = json.loads(EXAMPLE.read_text())
    request["drop"]["nodes"] = dict(SMALL_NODES)
    assert request["drop"]["risk"]["samples"] == 0
    path = tmp_path / "sortie.json"
    path.write_text(json.dumps(request))
    return path


def load_sortie(page: Page, path: Path) -> None:
    """Open the Sortie folder and give *Load sortie* the file."""
    plan_sortie = page.get_by_role("button", name="Plan sortie", exact=True)
    if not plan_sortie.is_visible():
        page.get_by_text("Sortie", exact=True).first.click()  # the folder, not the tab
        plan_sortie.wait_for(state="visible")
    button = page.get_by_role("button", name="Load sortie", exact=True)
    page.locator(f"#file_upload_{button.get_attribute('id')}").set_input_files(str(path))


STATUS_RECORDER = """() => {
    window.firedropStatusLines = [];
    new MutationObserver(() => {
        const status = document.querySelector(".firedrop-sortie-status");
        const lines = window.firedropStatusLines;
        if (status && lines[lines.length - 1] !== status.innerText) lines.push(status.innerText);
    }).observe(document.body, {subtree: true, childList: true, characterData: true});
}"""


def record_status_lines(page: Page) -> None:
    """Keep every text the sortie's status line shows in ``window.firedropStatusLines``: with
    small problems a progress line can stand for less than the test's 0.2 s poll."""
    page.evaluate(STATUS_RECORDER)


def wait_for_the_sortie(page: Page, timeout_s: float = 300.0) -> list[str]:
    """Every progress line seen until the Sortie tab shows a sortie; the lines."""
    seen: list[str] = []
    status = page.locator(".firedrop-sortie-status").first
    done = page.locator(".firedrop-sortie").first
    give_up = time.monotonic() + timeout_s
    while time.monotonic() < give_up:
        if status.count():
            text = status.inner_text()
            if text.startswith("Sortie not planned"):
                pytest.fail(text)
            if not seen or seen[-1] != text:
                seen.append(text)
        if done.count() and "Sortie " in done.inner_text():
            return seen
        time.sleep(0.2)
    pytest.fail(f"no sortie after {timeout_s:.0f} s; the status said {seen}")


def shown_rows(page: Page) -> dict[str, str]:
    table = page.locator(".firedrop-sortie table").first
    rows = {}
    for line in table.inner_text().splitlines():
        what, _, value = line.partition("\t")
        rows[what.strip()] = value.strip()
    return rows


def test_a_sortie_file_is_drawn_charted_and_a_drop_opens_in_the_plan_view(
    browser, viewer_url, client, tmp_path
):
    page = browser.new_page(viewport=VIEWPORT)
    page.goto(viewer_url)
    plan_button(page).wait_for(timeout=60_000)
    record_status_lines(page)
    load_sortie(page, sortie_file(tmp_path))
    page.get_by_role("tab", name="Sortie").click()
    progress = wait_for_the_sortie(page) + page.evaluate("window.firedropStatusLines")
    assert any(line.startswith("planning drops: ") for line in progress), progress

    # The page's words are the figures of the sortie the API returns.
    rows = shown_rows(page)
    sortie = client.poll_sortie(rows["Id"])
    assert isinstance(sortie, schemas.Sortie)
    assert len(sortie.drops) == 3 and {d.vehicle for d in sortie.drops} == {"alpha", "bravo"}
    assert rows["Rate"] == words.rate_words(sortie)
    assert rows["Sortie"] == words.headline(sortie)
    assert rows["Limited by"] == sortie.limits.words

    # The scene the browser holds: the fire line, a numbered marker per drop (a drop that
    # was not planned says so), a route per vehicle that flew, the base.
    scene = page.evaluate(SCENE_JS)
    assert scene["/sortie/fire_line"]["type"] == "LineSegmentsMessage"
    for drop in sortie.drops:
        label = scene[f"/sortie/drops/drop{drop.index}/label"]["text"]
        planned = drop.status == "optimal"
        assert label == (str(drop.index) if planned else f"{drop.index} ✕ {drop.status}")
    flown = {d.vehicle for d in sortie.drops if d.status == "optimal"}
    assert flown, "no drop of the example planned"
    for name in flown:
        assert scene[f"/sortie/routes/{name}"]["type"] == "LineSegmentsMessage"
    assert scene["/sortie/bases/base0/label"]["text"] == "base: alpha, bravo"

    # Drawn: the fire line's and the routes' colours are on the canvas (the thin routes
    # within 50 of their colour: the renderer draws (255, 127, 14) as about (240, 150, 38)).
    dismiss_notifications(page)
    time.sleep(1.0)
    canvas = scene_canvas(page).screenshot(path=str(SCREENSHOTS / "viewer-sortie-canvas.png"))
    assert colour_pixels(canvas, LINE_COLOR) > 30, "the fire line"
    names = [v.name for v in sortie.request.vehicles]
    for name in flown:
        route = colour_pixels(canvas, vehicle_color(names.index(name)), tolerance=50.0)
        assert route > 30, f"{name}'s route"

    # The timeline chart: a line per vehicle, the releases.
    page.locator(".u-title", has_text="Timeline").first.wait_for(timeout=20_000)
    (chart,) = [c for c in page.evaluate(UPLOT_TITLES_JS) if c["title"].startswith("Timeline")]
    assert chart["labels"] == ["t (s)", "alpha", "bravo", "release"]
    assert chart["finite"][-1] == sum(d.status == "optimal" for d in sortie.drops)
    page.screenshot(path=str(SCREENSHOTS / "viewer-sortie.png"))

    # A drop opened in the plan view: its plan fetched and shown as any plan.
    first = next(d for d in sortie.drops if d.status == "optimal")
    page.get_by_role("button", name="Open drop in plan view", exact=True).click()
    page.get_by_role("tab", name="Summary").click()
    shown = wait_for_summary_of_a_new_plan(page, previous_id=None)
    assert shown["Plan"] == first.plan_id
    assert shown["Heading"].startswith(f"{client.get_plan(first.plan_id).heading_deg:.1f}°")
    scene = page.evaluate(SCENE_JS)
    assert "/plans/plan1/path" in scene and "/sortie/fire_line" in scene
    page.screenshot(path=str(SCREENSHOTS / "viewer-sortie-drop.png"))
    page.close()
