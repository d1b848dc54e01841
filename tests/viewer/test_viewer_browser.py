"""The viewer in a real browser, against the real service.

Starts ``firedrop serve`` and ``firedrop view`` as processes on free ports, opens
the page in headless Chromium (Debian's, never a downloaded one) and drives it
as an operator would: press Plan, read the summary, move the wind, ask for the
impossible. Screenshots go to ``artifacts/screenshots/`` (kept by CI).

No skips: without /usr/bin/chromium these tests fail and say how to fix it.
"""

from __future__ import annotations

import io
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import numpy as np
import pytest
from PIL import Image
from playwright.sync_api import Browser, Page, expect, sync_playwright
from playwright.sync_api import TimeoutError as PlaywrightTimeoutError
from service_harness import WARM_UP_NODES as WARM_UP

import schemas
from firedrop.client import FiredropClient, PlanningError

pytestmark = [pytest.mark.browser, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
SCREENSHOTS = REPO / "artifacts" / "screenshots"
CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
# Small problems: these tests check what the page shows, not the optimum.
# (The immediate release has no release stage to discretise, so its nodes stay put.)
NODES = schemas.Nodes(approach=12, recovery=12)
DEADLINE_S = 30.0
"""The service's default FIREDROP_MAX_DEADLINE_S: on a loaded machine a 10 s plan left no
time for its risk (the plan's omitted said so, 2026-12-17)."""
VIEWPORT = {"width": 1600, "height": 1000}
QUIET_S = 2.0
"""The viewer's rest before a background re-plan, longer than its default 0.6 s: a
software renderer on a loaded machine can hold a drag's mouse moves that long apart,
which the viewer rightly takes as a rest (a second re-plan, CI of 2026-12-15)."""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(url: str, process: subprocess.Popen, log: Path, timeout_s: float, what: str) -> None:
    """Poll ``url`` until it answers 200; fail with the process's log if it dies."""
    give_up = time.monotonic() + timeout_s
    while time.monotonic() < give_up:
        if process.poll() is not None:
            pytest.fail(
                f"{what} exited with {process.returncode} before it was ready:\n{log.read_text()}"
            )
        try:
            if httpx.get(url, timeout=2.0).status_code == 200:
                return
        except httpx.HTTPError:
            pass
        time.sleep(0.25)
    pytest.fail(f"{what} was not ready at {url} after {timeout_s:.0f} s")


def stop(process: subprocess.Popen) -> int:
    """Ctrl-C, as an operator would; returns the exit code."""
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
        try:
            process.wait(timeout=20)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
    return process.returncode


@pytest.fixture(scope="module")
def service_url(tmp_path_factory) -> Iterator[str]:
    port = free_port()
    data_dir = tmp_path_factory.mktemp("firedrop-data")
    log = data_dir / "serve.log"
    # The logs go to files: an unread pipe fills up and stalls the process.
    process = subprocess.Popen(
        [sys.executable, "-m", "firedrop", "serve", "--host", "127.0.0.1", "--port", str(port)],
        cwd=REPO,
        # Its workers warm up for the tests' small problems (NODES: the immediate release's
        # 12/0/12 is the harness's 12,4,12), not the default request's, at a third of the cost.
        env={**os.environ, "FIREDROP_DATA_DIR": str(data_dir), "FIREDROP_WARM_UP_NODES": WARM_UP},
        stdout=log.open("w"),
        stderr=subprocess.STDOUT,
    )
    url = f"http://127.0.0.1:{port}"
    try:
        # Ready once its solver workers have built their problems (the conventional
        # drop's too): at the default nodes 100-120 s on a loaded 2-core machine,
        # 2026-12-17, and 283 s when a worker missed the pool's 180 s build limit and was
        # started again; at WARM_UP 3.4-3.6 s a worker (2026-12-25, in the full suite).
        wait_for(f"{url}/readyz", process, log, 480.0, "firedrop serve")
        yield url
    finally:
        stop(process)


@pytest.fixture(scope="module")
def viewer_url(service_url, tmp_path_factory) -> Iterator[str]:
    port = free_port()
    log = tmp_path_factory.mktemp("firedrop-view") / "view.log"
    process = subprocess.Popen(
        [
            *(sys.executable, "-m", "firedrop", "view", "--server", service_url),
            *("--port", str(port), "--replan-quiet-s", str(QUIET_S)),
        ],
        cwd=REPO,
        stdout=log.open("w"),
        stderr=subprocess.STDOUT,
    )
    url = f"http://127.0.0.1:{port}"
    try:
        wait_for(url, process, log, 60.0, "firedrop view")
        yield url
    finally:
        # The CLI's contract: block until Ctrl-C, then return 0.
        assert stop(process) == 0


@pytest.fixture(scope="module")
def browser() -> Iterator[Browser]:
    assert CHROMIUM.exists(), (
        f"{CHROMIUM} is missing: install Debian's chromium (make browser) to run the viewer tests"
    )
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        yield browser
        browser.close()


@pytest.fixture
def client(service_url) -> Iterator[FiredropClient]:
    with FiredropClient(service_url) as c:
        yield c


@pytest.fixture
def page(browser, viewer_url) -> Iterator[Page]:
    page = browser.new_page(viewport=VIEWPORT)
    page.goto(viewer_url)
    plan_button(page).wait_for(timeout=60_000)
    yield page
    page.close()


# Operating the page.


def plan_button(page: Page):
    return page.get_by_role("button", name="Plan", exact=True)


def input_box(page: Page, label: str):
    """The typing box of a viser number or slider row, found by the row's label."""
    row = page.locator("div.mantine-Flex-root", has=page.locator("label", has_text=label)).last
    return row.locator("input.mantine-NumberInput-input").first


def type_value(page: Page, label: str, value: float) -> None:
    box = input_box(page, label)
    box.fill(str(value))
    box.press("Enter")


def drag_slider(page: Page, label: str, fraction: float, steps: int) -> None:
    """Drag a slider's thumb right by ``fraction`` of its track, in ``steps`` mouse moves."""
    row = page.locator("div.mantine-Flex-root", has=page.locator("label", has_text=label)).last
    track = row.locator(".mantine-Slider-root").first.bounding_box()
    thumb = row.locator("[role=slider]").first.bounding_box()
    x, y = thumb["x"] + thumb["width"] / 2, thumb["y"] + thumb["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + fraction * track["width"], y, steps=steps)
    page.mouse.up()


def open_folder(page: Page, title: str) -> None:
    """Expand a collapsed GUI folder so its inputs can be typed into."""
    if input_box(page, "Nodes approach").is_visible():
        return
    page.get_by_text(title, exact=True).first.click()
    input_box(page, "Nodes approach").wait_for(state="visible")


def set_small_problem(page: Page, payload_kg: float) -> None:
    open_folder(page, "Solver")
    type_value(page, "Nodes approach", NODES.approach)
    type_value(page, "Nodes recovery", NODES.recovery)
    # The service's longest deadline: a plan that spends its deadline solving leaves out
    # its Monte Carlo and its conventional drop (the plan's omitted), which these tests read.
    type_value(page, "Deadline (s)", DEADLINE_S)
    type_value(page, "Payload (kg)", payload_kg)


def summary_rows(page: Page) -> dict[str, str]:
    """The summary table as {figure: value}, read from the page."""
    table = page.locator("table", has_text="Figure").first
    rows = {}
    for line in table.inner_text().splitlines():
        label, _, value = line.partition("\t")
        rows[label.strip()] = value.strip()
    return rows


def shown_plan_id(page: Page) -> str | None:
    """The id of the plan the summary shows now, if any (the GUI outlives a page)."""
    table = page.locator("table", has_text="Release height")
    return summary_rows(page).get("Plan") if table.count() else None


def press_plan(page: Page) -> dict[str, str]:
    """Press Plan and wait until the summary shows the new plan; return its rows."""
    before = shown_plan_id(page)
    plan_button(page).click()
    return wait_for_summary_of_a_new_plan(page, previous_id=before)


def wait_for_summary_of_a_new_plan(page: Page, previous_id: str | None) -> dict[str, str]:
    give_up = time.monotonic() + 90.0
    while time.monotonic() < give_up:
        table = page.locator("table", has_text="Release height")
        if table.count() and table.first.is_visible():
            rows = summary_rows(page)
            if rows.get("Plan") and rows["Plan"] != previous_id:
                return rows
        time.sleep(0.2)
    pytest.fail(f"no new plan in the summary; status says: {status_text(page)}")


def status_text(page: Page) -> str:
    box = page.locator(".firedrop-error, .firedrop-warning, .firedrop-info").first
    return box.inner_text() if box.count() else "(no status)"


def dismiss_notifications(page: Page) -> None:
    """Close viser's "software WebGL" notice so it does not cover the screenshots."""
    for button in page.locator(".mantine-Notification-root button").all():
        if button.is_visible():
            try:
                button.click(timeout=2_000)
            except PlaywrightTimeoutError:
                pass  # It closed itself between the look and the click (auto-close).


def screenshot(page: Page, name: str) -> bytes:
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    return page.screenshot(path=str(SCREENSHOTS / f"{name}.png"))


def scene_canvas(page: Page):
    """Viser's WebGL canvas: the largest canvas on the page (uPlot draws small ones)."""
    canvases = page.locator("canvas").all()
    areas = [(c.bounding_box() or {"width": 0, "height": 0}) for c in canvases]
    return canvases[int(np.argmax([a["width"] * a["height"] for a in areas]))]


def normalise(text: str) -> str:
    return " ".join(text.split())


# The tests.


def test_plan_shows_the_figures_of_the_services_plan(page, client):
    set_small_problem(page, payload_kg=0.85)
    rows = press_plan(page)

    plan = client.get_plan(rows["Plan"])
    assert plan.status == "optimal"
    # The GUI's values reached the service as a request.
    assert plan.request.nodes == NODES
    assert plan.request.payload.mass_kg == pytest.approx(0.85)
    # The page shows the figures of the plan the API returns.
    release = plan.release
    assert rows["Heading"] == f"{plan.heading_deg:.1f}° (compass, clockwise from north)"
    assert rows["Release height"].startswith(f"{release.height_above_terrain_m:.1f} m")
    assert rows["Release distance"].startswith(f"{release.horizontal_distance_m:.1f} m")
    # One release speed, the command line's: |v| over the ground, then its parts.
    from firedrop.summary import abort_gate_words, plan_summary, release_speed_words

    speed = release_speed_words(release.velocity_mps)
    assert rows["Release speed"] == speed
    assert speed in plan_summary("x", plan.model_dump(mode="json"))
    assert rows["Release time"] == f"t_rel {release.time_s:.2f} s"
    assert rows["Fall time"] == f"t_ff {release.fall_time_s:.2f} s"
    assert rows["Miss distance"].startswith(f"{plan.verification.miss_distance_m:.2f} m")
    # The abort gate of the service's plan, and the verdict's line first (this service's
    # planner judges none yet: "no verdict", plainly).
    assert plan.abort_gate is not None and plan.abort_gate.time_s < release.time_s
    assert rows["Abort gate"] == abort_gate_words(plan.abort_gate.model_dump())
    verdict = page.locator(".firedrop-verdict").first
    assert verdict.get_attribute("data-verdict") == (
        "none" if plan.verdict is None else ("go" if plan.verdict.go else "no-go")
    )

    dismiss_notifications(page)
    time.sleep(1.0)  # Let the animation draw a few frames.
    screenshot(page, "viewer-plan")
    canvas_png = scene_canvas(page).screenshot(path=str(SCREENSHOTS / "viewer-canvas.png"))
    pixels = np.asarray(Image.open(io.BytesIO(canvas_png)).convert("RGB"), dtype=np.float64)
    # A blank canvas is one colour; the scene has terrain, grid, path and labels.
    assert pixels.shape[0] > 300 and pixels.shape[1] > 300
    assert pixels.var(axis=(0, 1)).sum() > 100.0
    assert len(np.unique(pixels.reshape(-1, 3), axis=0)) > 50

    page.get_by_role("tab", name="Plots").click()
    page.locator(".u-title", has_text="Speed").first.wait_for(timeout=10_000)
    screenshot(page, "viewer-plots")


def test_moving_the_wind_replans_once_in_the_background(page, client):
    set_small_problem(page, payload_kg=0.85)
    type_value(page, "Wind speed", 0.0)
    first = press_plan(page)
    count_before = len(client.list_plans(limit=100).items)

    # An operator pauses the animation and drags the wind slider: a burst of
    # updates, then a rest. (Paused, because a software renderer playing the
    # animation delivers a drag's updates seconds apart, which is a rest each.)
    page.get_by_role("button", name="Pause").click()
    # The slider spans the service's 0-40 m/s: a tenth of it is a wind the paper's drone flies.
    drag_slider(page, "Wind speed", fraction=0.1, steps=12)
    dragged_to = float(input_box(page, "Wind speed").input_value())
    assert dragged_to > 0.0
    rows = wait_for_summary_of_a_new_plan(page, previous_id=first["Plan"])
    time.sleep(QUIET_S + 1.0)  # Longer than the viewer's quiet period: nothing more may follow.

    plans = client.list_plans(limit=100).items
    assert len(plans) == count_before + 1, "one re-plan for the whole drag, not one per step"
    newest = client.get_plan(rows["Plan"])
    assert newest.request.environment.wind.speed_mps == pytest.approx(dragged_to)
    if newest.replanned_from is not None:
        assert newest.replanned_from == first["Plan"]
    screenshot(page, "viewer-replanned")


def test_clicking_the_terrain_places_the_target(page):
    page.get_by_role("button", name="Pick target on terrain").click()
    canvas = scene_canvas(page).bounding_box()
    # Below the middle of the view: the terrain, not the sky.
    page.mouse.click(canvas["x"] + 0.4 * canvas["width"], canvas["y"] + 0.8 * canvas["height"])
    page.get_by_text("Target at east").wait_for(timeout=20_000)
    east = float(input_box(page, "East (m)").input_value())
    north = float(input_box(page, "North (m)").input_value())
    assert (east, north) != (0.0, 0.0)
    assert f"east {east:.1f} m, north {north:.1f} m" in status_text(page)
    screenshot(page, "viewer-target-picked")
    type_value(page, "East (m)", 0.0)
    type_value(page, "North (m)", 0.0)


def test_an_impossible_payload_shows_the_services_message(page, client):
    # Far more than 40.8 N of usable thrust can hold: thrust-to-weight below 1.
    heavy = 5.0
    tick(page, "Re-plan on change", False)
    set_small_problem(page, payload_kg=heavy)
    type_value(page, "Wind speed", 0.0)
    plan_button(page).click()
    alert = page.locator(".firedrop-error")
    alert.wait_for(timeout=60_000)

    with pytest.raises(PlanningError) as refused:
        client.plan(schemas.PlanRequest(payload=schemas.Payload(mass_kg=heavy), nodes=NODES))
    assert refused.value.status == 422
    assert normalise(alert.inner_text()) == normalise(str(refused.value))
    # Said once: the refused field's words are not repeated under the detail.
    assert alert.inner_text().count("cannot hover") == 1
    notice = page.locator(".mantine-Notification-root", has_text="cannot hover")
    notice.first.wait_for(timeout=20_000)
    page.locator("label", has_text="⚠ Payload (kg)").first.wait_for(timeout=20_000)
    dismiss_notifications(page)
    screenshot(page, "viewer-impossible-payload")
    tick(page, "Re-plan on change", True)


def colour_pixels(png: bytes, rgb: tuple[int, int, int], tolerance: float = 30.0) -> int:
    """How many pixels of a screenshot are within ``tolerance`` of ``rgb``."""
    pixels = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.float64)
    return int((np.linalg.norm(pixels - np.array(rgb), axis=-1) < tolerance).sum())


def show_plume(page: Page, shown: bool) -> None:
    """Tick *Show fire plume* in the Safety folder (opening it if it is collapsed)."""
    box = page.get_by_role("checkbox", name="Show fire plume")
    if not box.is_visible():
        page.get_by_text("Safety", exact=True).first.click()
        box.wait_for(state="visible")
    tick(page, "Show fire plume", shown)


def test_the_risk_shows_the_landing_ellipse_and_warns_above_the_threshold(page, client):
    from viewer.geometry.risk import SAMPLE_FLIGHTS
    from viewer.text.risk import worst_contact
    from viewer.views.risk import ELLIPSE_COLORS

    set_small_problem(page, payload_kg=0.85)
    type_value(page, "Wind speed", 0.0)
    rows = press_plan(page)
    # After the impossible-payload test this plan may be a background wind re-plan
    # (the plan on screen had another wind): it must carry its risk all the same.
    plan = client.get_plan(rows["Plan"])
    assert plan.risk is not None, f"no risk: omitted {plan.omitted}, from {plan.replanned_from}"
    assert len(plan.risk.sample_flights or []) == SAMPLE_FLIGHTS
    _, worst = worst_contact(plan.risk)
    assert worst > 0.0, "the paper's drop touches the terrain in some open-loop flights"

    box = page.locator(".firedrop-risk").first
    box.wait_for(timeout=20_000)
    threshold = input_box(page, "Warn above P(contact)")
    if not threshold.is_visible():
        page.get_by_text("Risk", exact=True).first.click()  # the folder starts collapsed
        threshold.wait_for(state="visible")
    type_value(page, "Warn above P(contact)", worst / 2)  # below the plan's figure: warn
    page.locator(".firedrop-risk[data-warn='true']").wait_for(timeout=20_000)
    headline = page.locator(".firedrop-risk-headline").first
    assert "ground contact likely" in headline.inner_text()
    assert "rgb(192, 57, 43)" in headline.evaluate("e => getComputedStyle(e).color")
    closed = plan.risk.closed_loop
    assert f"CEP50 {closed.cep50_m:.2f} m, CEP90 {closed.cep90_m:.2f} m" in box.inner_text()

    page.get_by_role("button", name="Pause").click()
    # The fire plume stands over the target, translucent: seen through it the ellipses'
    # colours are blended, so it is hidden for the colour count.
    show_plume(page, False)
    dismiss_notifications(page)
    time.sleep(1.0)
    canvas = scene_canvas(page).screenshot(path=str(SCREENSHOTS / "viewer-risk-canvas.png"))
    assert colour_pixels(canvas, ELLIPSE_COLORS["50 %"]) > 20, "the 50 % landing ellipse"
    assert colour_pixels(canvas, ELLIPSE_COLORS["90 %"]) > 20, "the 90 % landing ellipse"
    screenshot(page, "viewer-risk-warning")

    type_value(page, "Warn above P(contact)", 1.0)  # nothing passes 1: no warning
    page.locator(".firedrop-risk[data-warn='false']").wait_for(timeout=20_000)
    show_plume(page, True)
    page.get_by_role("button", name="Play").click()


# Issue 20: export, scenarios, a scene you can read.


def open_folder_of(page: Page, title: str, inner: str) -> None:
    """Expand the GUI folder ``title`` unless the button ``inner`` in it already shows."""
    button = page.get_by_role("button", name=inner, exact=True)
    if not button.is_visible():
        page.get_by_text(title, exact=True).first.click()
        button.wait_for(state="visible")


def test_the_north_arrow_and_scale_bar_stay_on_screen(page):
    north = page.locator(".firedrop-north").first
    scale = page.locator(".firedrop-scale").first
    north.wait_for(state="visible", timeout=20_000)
    assert scale.is_visible() and float(scale.get_attribute("data-metres")) > 0
    canvas = scene_canvas(page).bounding_box()
    box = north.bounding_box()
    # Over the 3D view, wherever the camera goes.
    assert canvas["x"] <= box["x"] <= canvas["x"] + canvas["width"]
    page.mouse.move(canvas["x"] + canvas["width"] / 2, canvas["y"] + canvas["height"] / 2)
    page.mouse.wheel(0, -2000)  # zoom in
    time.sleep(1.0)
    assert north.is_visible() and scale.is_visible()


def test_a_plan_downloads_as_an_export_and_as_json(page, client, tmp_path):
    set_small_problem(page, payload_kg=0.85)
    rows = press_plan(page)
    open_folder_of(page, "Export", "Download export")
    with page.expect_download(timeout=30_000) as download:
        page.get_by_role("button", name="Download export", exact=True).click()
    path = tmp_path / download.value.suggested_filename
    download.value.save_as(path)
    assert path.name.endswith("trajectory.csv") and rows["Plan"] in path.name
    assert path.read_text() == client.trajectory(rows["Plan"], format="csv")
    with page.expect_download(timeout=30_000) as download:
        page.get_by_role("button", name="Download plan JSON", exact=True).click()
    download.value.save_as(tmp_path / "plan.json")
    assert schemas.Plan.model_validate_json((tmp_path / "plan.json").read_text()).id == rows["Plan"]
    assert rows["Plan"] in page.locator(".firedrop-plan-url a").first.get_attribute("href")


def test_a_saved_scenario_loads_back_to_the_same_request(page, client, tmp_path):
    set_small_problem(page, payload_kg=0.85)
    tick(page, "Re-plan on change", False)
    open_folder_of(page, "Scenario", "Save scenario")
    name = page.locator("div.mantine-Flex-root", has=page.locator("label", has_text="Plan name"))
    name.last.locator("input").first.fill("ridge east")
    name.last.locator("input").first.press("Enter")
    type_value(page, "Wind speed", 6.0)
    with page.expect_download(timeout=30_000) as download:
        page.get_by_role("button", name="Save scenario", exact=True).click()
    saved = tmp_path / "scenario.json"
    download.value.save_as(saved)
    assert download.value.suggested_filename == "firedrop-ridge-east.json"
    sent = schemas.PlanRequest.model_validate_json(saved.read_text())
    assert sent.name == "ridge east" and sent.environment.wind.speed_mps == 6.0

    type_value(page, "Wind speed", 1.0)  # changed after saving: the file must win
    before = shown_plan_id(page)
    page.locator("input[type=file]").first.set_input_files(str(saved))
    rows = wait_for_summary_of_a_new_plan(page, previous_id=before)
    planned = client.get_plan(rows["Plan"]).request.model_dump(mode="json")
    expected = sent.model_dump(mode="json")
    # The planner rebuilds the echoed request from its scenario and (so far) leaves the
    # name out; the viewer lists the name it sent.
    planned.pop("name"), expected.pop("name")
    assert planned == expected
    assert float(input_box(page, "Wind speed").input_value()) == 6.0
    page.get_by_text("ridge east: ").first.wait_for(timeout=20_000)
    tick(page, "Re-plan on change", True)


def test_the_comparison_uses_short_labels_and_highlights_what_differs(page, client):
    tick(page, "Re-plan on change", False)
    set_small_problem(page, payload_kg=0.85)
    type_value(page, "Wind speed", 0.0)
    press_plan(page)
    type_value(page, "Wind speed", 4.0)
    press_plan(page)
    page.get_by_role("tab", name="Compare").click()
    table = page.locator("table.firedrop-compare").first
    table.wait_for(timeout=20_000)
    header = table.locator("thead").inner_text()
    # B's label names what differs from A: the wind.
    assert "A: #" in header and "B: #" in header and "wind 4 m/s" in header
    differs = table.locator("tr.firedrop-differs")
    assert differs.count() >= 1 and "Wind" in differs.first.inner_text()
    dismiss_notifications(page)
    screenshot(page, "viewer-compare")
    page.get_by_role("tab", name="Summary").click()
    tick(page, "Re-plan on change", True)


# Issue 18: the safety modes, the stuck-payload branch, the plume, the conventional ghost.


def tick(page: Page, label: str, checked: bool) -> None:
    """Set a checkbox and wait for the viewer to show it set: viser's checkboxes take their
    state from the server, and under load Playwright's check() looked before the echo came
    back ("Clicking the checkbox did not change its state")."""
    box = page.get_by_role("checkbox", name=label)
    if box.is_checked() != checked:
        box.click()
    expect(box).to_be_checked(checked=checked, timeout=15_000)


def canvas_pixels(page: Page, name: str) -> np.ndarray:
    png = scene_canvas(page).screenshot(path=str(SCREENSHOTS / f"{name}.png"))
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)


def test_the_failsafe_mode_reaches_the_request_and_its_branch_and_ghost_are_drawn(page, client):
    from viewer.geometry import safety

    tick(page, "Re-plan on change", False)
    set_small_problem(page, payload_kg=0.85)
    type_value(page, "Wind speed", 0.0)
    failsafe = page.get_by_role("checkbox", name="Stuck-payload failsafe")
    if not failsafe.is_visible():
        page.get_by_text("Safety", exact=True).first.click()  # the folder starts collapsed
        failsafe.wait_for(state="visible")
    tick(page, "Stuck-payload failsafe", True)
    tick(page, "Zone radius from footprint", False)
    type_value(page, "Fire zone radius (m)", 6.0)
    type_value(page, "Plume height (m)", 18.0)
    rows = press_plan(page)

    plan = client.get_plan(rows["Plan"])
    assert plan.request.safety.failsafe == "stuck_payload"
    assert plan.request.fire_zone.radius_m == 6.0 and plan.request.fire_zone.plume_height_m == 18.0
    assert plan.failsafe_trajectory is not None and plan.exposure is not None
    survives = plan.verification.survives_release_failure
    failsafe_row = rows["Stuck-payload failsafe"]
    assert ("survives" in failsafe_row) == survives and ("crashes" in failsafe_row) != survives
    assert rows["Exposure"].startswith(f"{plan.exposure.time_in_zone_s:.2f} s inside")
    if plan.exposure_ratio is not None:
        assert rows["Exposure ratio"].startswith(f"{plan.exposure_ratio:.2f} (conventional")

    # The branch in its own colour, marked by the verdict. Paused first, so that only the
    # ghost differs between the two pictures below: the summary shows before the player
    # loads the plan (and plays it), so wait for the player's Play to come back after Pause.
    time.sleep(2.0)
    page.get_by_role("button", name="Pause").click()
    page.get_by_role("button", name="Play", exact=True).wait_for(timeout=20_000)
    dismiss_notifications(page)
    time.sleep(1.0)
    color = safety.FAILSAFE_SURVIVES_COLOR if survives else safety.FAILSAFE_CRASH_COLOR
    with_ghost = canvas_pixels(page, "viewer-failsafe-canvas")
    near = np.linalg.norm(with_ghost - np.array(color), axis=-1) < 30.0
    # (Its label is drawn in WebGL, not in the page's text: test_viewer_safety_view reads it.)
    assert near.sum() > 20, "the failsafe branch in its verdict's colour"
    screenshot(page, "viewer-failsafe")

    # The conventional ghost is in the scene: hiding it changes the picture, showing it back
    # restores it.
    assert plan.conventional is not None and plan.conventional.status == "optimal"
    tick(page, "Show conventional drop", False)
    time.sleep(1.0)
    without_ghost = canvas_pixels(page, "viewer-failsafe-no-ghost")
    changed = (np.abs(with_ghost - without_ghost).sum(axis=-1) > 30).sum()
    assert changed > 50, "the conventional drop's ghost was on screen"
    assert page.get_by_role("button", name="Play", exact=True).is_visible(), "still paused"
    tick(page, "Show conventional drop", True)
    tick(page, "Stuck-payload failsafe", False)
    tick(page, "Zone radius from footprint", True)
    page.get_by_role("button", name="Play").click()
    tick(page, "Re-plan on change", True)


# Issue 20: the plots follow the animation, the keys, the A/B overlay. No solver is needed to
# see where the charts' lines are drawn: the viewer runs in this process against the fake
# service (made-up plans), so this test does not wait for the real service's workers.

UPLOTS_JS = """() => Object.values(window.__viserTestpoints?.uplots ?? {}).map(({chart}) => {
    const labels = chart.series.map((s) => s.label);
    const now = labels.indexOf("now");
    const finite = chart.data.map((column) => Array.from(column).filter(Number.isFinite).length);
    let nowAt = null;
    if (now >= 0) {
        const k = Array.from(chart.data[now]).findIndex(Number.isFinite);
        nowAt = chart.data[0][k];
    }
    return {title: chart.root.querySelector(".u-title")?.textContent ?? "", labels, finite, nowAt};
})"""
"""What each mounted uPlot chart draws, read from viser's test hook (``__viserTestpoints``)."""


@pytest.fixture
def made_up_viewer() -> Iterator[tuple[object, str]]:
    import viser
    from fake_service import FakeService
    from fake_service import free_port as free_viser_port

    from viewer.app import ViewerApp

    server = viser.ViserServer(host="127.0.0.1", port=free_viser_port(), verbose=False)
    app = ViewerApp(server, FakeService())
    try:
        yield app, f"http://127.0.0.1:{server.get_port()}"
    finally:
        app.close()
        server.stop()


def wait_until(condition, what: str, timeout_s: float = 20.0) -> None:
    give_up = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > give_up:
            pytest.fail(f"{what} after {timeout_s:.0f} s")
        time.sleep(0.1)


def plan_charts_now(page: Page) -> list[float]:
    """Where the Plots tab's now lines stand, one per chart."""
    return [c["nowAt"] for c in page.evaluate(UPLOTS_JS) if c["nowAt"] is not None]


def test_the_plots_follow_the_animation_keys_act_and_compare_overlays_a_and_b(
    browser, made_up_viewer
):
    app, url = made_up_viewer
    page = browser.new_page(viewport=VIEWPORT)
    page.goto(url)
    plan_button(page).wait_for(timeout=60_000)
    page.keyboard.press("p")  # P plans, as the button does
    wait_until(lambda: len(app.history) == 1, "no plan from the P key")
    plan_button(page).click()
    wait_until(lambda: len(app.history) == 2, "no second plan")

    # While it plays, every chart's now line moves with the animation.
    page.get_by_role("tab", name="Plots").click()
    wait_until(lambda: len(plan_charts_now(page)) == 5, "the five charts have no now line")
    before = plan_charts_now(page)
    time.sleep(1.0)
    after = plan_charts_now(page)
    assert len(set(after)) == 1, "all charts show one time"
    assert after != before, "the now line did not move while the plan played"
    screenshot(page, "viewer-plots-now-line")

    # Space pauses (typing focus out of the way first: keys typed into inputs are the inputs').
    page.evaluate("document.activeElement?.blur()")
    page.keyboard.press("Space")
    wait_until(lambda: not app.player.playback.playing, "Space did not pause")
    page.get_by_role("button", name="Play", exact=True).wait_for(timeout=10_000)
    time.sleep(0.6)  # Past the player's follow period: the line has caught up and stays.
    paused = plan_charts_now(page)
    time.sleep(0.6)
    assert plan_charts_now(page) == paused
    assert paused[0] == pytest.approx(app.player.playback.time_s, abs=0.06)
    framed: list[bool] = []
    app.frame = lambda release_zone=False: framed.append(release_zone)
    page.keyboard.press("f")
    wait_until(lambda: framed == [False], "F did not frame the plan")

    # Compare: A and B's charts overlaid, two plans' series in each, labelled by plan.
    page.get_by_role("tab", name="Compare").click()
    wait_until(
        lambda: len([c for c in page.evaluate(UPLOTS_JS) if "A and B" in c["title"]]) == 5,
        "no A/B overlay",
    )
    for chart in (c for c in page.evaluate(UPLOTS_JS) if "A and B" in c["title"]):
        a = [k for k, label in enumerate(chart["labels"]) if label.startswith("A ")]
        b = [k for k, label in enumerate(chart["labels"]) if label.startswith("B ")]
        assert a and len(a) == len(b), chart["labels"]
        assert all(chart["finite"][k] > 10 for k in a + b), "each plan's curve is drawn"
    dismiss_notifications(page)
    screenshot(page, "viewer-compare-overlay")
    page.close()


# The operator's second pass: the verdict first, hover texts, readable plots and labels, a
# refusal where the operator looks, a stale plan that cannot be exported. No solver: the
# viewer runs in this process against the fake service, one page for the tests below.

CAMERA_JS = """() => {
    const camera = window.__viserMutable.camera;
    const canvas = camera.userData?.canvas ?? document.querySelector("canvas");
    const root = window.__viserSceneTree.getState()[""];
    return {view: Array.from(camera.matrixWorldInverse.elements),
            projection: Array.from(camera.projectionMatrix.elements),
            root_wxyz: Array.from(root.wxyz ?? [1, 0, 0, 0]),
            root_position: Array.from(root.position ?? [0, 0, 0]),
            width: canvas.clientWidth, height: canvas.clientHeight};
}"""
"""The browser's camera, and the turn from the scene's frame (ENU, z up) into three.js's."""


def browser_projection(camera: dict) -> np.ndarray:
    """The browser's matrix from a scene point (ENU) to clip space: its projection, its
    view and the scene root's turn (viser's up direction), as three.js composes them."""
    import viser.transforms as vtf

    view = np.array(camera["view"]).reshape(4, 4).T  # three.js stores column-major
    projection = np.array(camera["projection"]).reshape(4, 4).T
    root = np.eye(4)
    root[:3, :3] = vtf.SO3(np.array(camera["root_wxyz"])).as_matrix()
    root[:3, 3] = camera["root_position"]
    return projection @ view @ root


MEASURE_JS = """([text, px]) => {
    const stack = '-apple-system, BlinkMacSystemFont, "Segoe UI", "Roboto", '
        + '"Helvetica Neue", Arial, sans-serif';
    const ctx = document.createElement("canvas").getContext("2d");
    ctx.font = `${px}px ${stack}`;
    const m = ctx.measureText(text);
    return [m.width, m.fontBoundingBoxAscent + m.fontBoundingBoxDescent];
}"""
"""The browser's own measure of a label's text, in the font stack viser's labels use."""


@pytest.fixture(scope="module")
def operator_viewer(browser):
    import viser
    from fake_service import FakeService
    from fake_service import free_port as free_viser_port

    from viewer.app import ViewerApp

    service = FakeService()
    service.solvers = [
        schemas.SolverProgress(
            state="compiling", compiled=7, total=19, first_compiled=7, first_total=7
        )
    ]
    server = viser.ViserServer(host="127.0.0.1", port=free_viser_port(), verbose=False)
    app = ViewerApp(server, service)
    page = browser.new_page(viewport=VIEWPORT)
    page.goto(f"http://127.0.0.1:{server.get_port()}")
    plan_button(page).wait_for(timeout=60_000)
    try:
        yield app, service, page
    finally:
        page.close()
        app.close()
        server.stop()


def label_boxes(app, page) -> list[tuple[str, tuple[float, float, float, float]]]:
    """Every label the browser shows, as a box in canvas px: projected with the browser's
    camera, sized with the browser's font, hung by viser's anchor rule (0.2 line padding)."""
    camera = page.evaluate(CAMERA_JS)
    to_clip = browser_projection(camera)
    boxes = []
    for label in app.labels.labels():
        handle = app.labels._entries[label.name].handle
        if not handle.visible:
            continue
        clip = to_clip @ np.append(label.position_m, 1.0)
        if clip[3] <= 0:
            continue
        x = (clip[0] / clip[3] + 1) / 2 * camera["width"]
        y = (1 - clip[1] / clip[3]) / 2 * camera["height"]
        width, line = page.evaluate(MEASURE_JS, [handle.text, 12 * handle.font_screen_scale])
        pad = 0.2 * line
        w, h = width + pad, line + pad
        vertical, _, horizontal = handle.anchor.partition("-")
        left = {"left": x, "right": x - w}.get(horizontal, x - w / 2)
        top = {"top": y, "bottom": y - h}.get(vertical, y - h / 2)
        if 0 <= x <= camera["width"] and 0 <= y <= camera["height"]:
            boxes.append((handle.text, (left, top, left + w, top + h)))
    return boxes


def test_the_summary_leads_with_the_verdict_and_the_scene_and_plots_read(operator_viewer):
    from viewer.geometry import animation
    from viewer.geometry.labels import overlaps

    app, service, page = operator_viewer
    plan_button(page).click()
    wait_until(lambda: len(app.history) == 1, "no plan")
    plan_button(page).click()
    wait_until(lambda: len(app.history) == 2, "no second plan")
    # The verdict first, large, and plainly "no verdict" when the plan carries none.
    verdict = page.locator(".firedrop-verdict").first
    verdict.wait_for(timeout=20_000)
    assert verdict.get_attribute("data-verdict") == "none"
    assert "NO VERDICT" in verdict.inner_text()
    table = page.locator("table.firedrop-summary").first
    assert verdict.bounding_box()["y"] < table.bounding_box()["y"]
    assert float(verdict.evaluate("e => parseFloat(getComputedStyle(e.firstChild).fontSize)")) > 20
    # The first row decides something; the 32-character id is at the bottom.
    assert table.locator("tbody tr").first.inner_text().startswith("Status")
    # Symbols have hover texts: v_nd in the peak speed, t_rel in the release time.
    for symbol in ("v_nd", "t_rel", "t_ff"):
        term = table.locator("abbr.firedrop-term", has_text=symbol).first
        assert symbol in (term.get_attribute("title") or "")
    # The compile's progress, where the operator plans.
    assert "solvers: 7 of 19 compiled" in page.locator(".firedrop-solvers").first.inner_text()

    # At the default camera (the side view each Plan frames), no two labels overlap, and
    # the vehicle is drawn large enough to see.
    page.get_by_role("button", name="Pause").click()
    dismiss_notifications(page)
    time.sleep(2.0)  # the camera's report, the board's layout, a few frames
    screenshot(page, "viewer-labels-default-camera")
    boxes = label_boxes(app, page)
    assert len(boxes) >= 6, boxes  # the site's and the inspected plan's, A and B tags
    texts = [text for text, _ in boxes]
    assert "A: #1" in texts and "B: #2" in texts and any("abort gate" in t for t in texts)
    for i, (text_a, a) in enumerate(boxes):
        for text_b, b in boxes[i + 1 :]:
            assert not overlaps(a, b, gap_px=0.0), (text_a, text_b)
    camera = page.evaluate(CAMERA_JS)
    focal = np.array(camera["projection"]).reshape(4, 4).T[1, 1] * camera["height"] / 2
    at = np.asarray(app.vehicle.vehicle.position) + np.asarray(app.vehicle.frame.position)
    depth = (browser_projection(camera) @ np.append(at, 1.0))[3]  # w: the depth
    assert app.vehicle.scale * animation.MODEL_SPAN_M * focal / depth > 40.0

    # Plots: a full y label, legend values that never read "--", and the second plan's
    # charts updated in place (not mounted anew, blank for seconds).
    page.get_by_role("tab", name="Plots").click()
    page.locator(".u-title", has_text="Height above terrain").first.wait_for(timeout=20_000)
    legends = page.locator(".u-legend").all_inner_texts()
    assert legends and all("--" not in text for text in legends)
    assert "h_min (m)" in " ".join(legends) and "v_nd (m/s)" in " ".join(legends)
    handles = list(app.results.charts._handles)
    plan_button(page).click()
    wait_until(lambda: len(app.history) == 3, "no third plan")
    assert app.results.charts._handles == handles
    screenshot(page, "viewer-plots-legend")
    page.get_by_role("tab", name="Summary").click()


def test_a_refusal_is_notified_once_marks_its_control_and_stales_the_plan(operator_viewer):
    app, service, page = operator_viewer
    if not app.history.latest:
        plan_button(page).click()
        wait_until(lambda: len(app.history) >= 1, "no plan")
    tick(page, "Re-plan on change", True)
    service.refuse_with = PlanningError(
        422,
        schemas.Problem(
            title="Scenario not flyable",
            status=422,
            detail="the planner cannot fly this scenario: payload.mass_kg: cannot hover",
            errors=[schemas.FieldError(loc="payload.mass_kg", message="cannot hover")],
        ),
    )
    type_value(page, "Payload (kg)", 5.0)
    notice = page.locator(".mantine-Notification-root", has_text="cannot hover").first
    notice.wait_for(timeout=30_000)
    assert page.locator(".mantine-Notification-root", has_text="cannot hover").count() == 1
    assert status_text(page).count("cannot hover") == 1  # once, not twice
    page.locator("label", has_text="⚠ Payload (kg)").first.wait_for(timeout=10_000)
    page.locator(".firedrop-stale-note", has_text="NOT THE CURRENT INPUTS").first.wait_for(
        timeout=10_000
    )
    open_folder_of(page, "Export", "Download export")
    assert page.get_by_role("button", name="Download export", exact=True).is_disabled()
    assert page.get_by_role("button", name="Download plan JSON", exact=True).is_disabled()
    screenshot(page, "viewer-refusal")

    # Back to the plan's inputs: current again, nothing of the refusal left on screen.
    service.refuse_with = None
    type_value(page, "Payload (kg)", 0.85)
    page.get_by_text("The plan shown is for the current inputs.").first.wait_for(timeout=30_000)
    wait_until(lambda: page.locator(".firedrop-stale-note").count() == 0, "still stale")
    # The app takes the notice down; the browser removes it after its exit transition.
    notices = page.locator(".mantine-Notification-root", has_text="cannot hover")
    wait_until(lambda: notices.count() == 0, "the refusal's notice still shown")
    assert page.locator("label", has_text="⚠").count() == 0
    assert not page.get_by_role("button", name="Download export", exact=True).is_disabled()


# A real site: a DEM and obstacles uploaded from the browser, drawn. On the shared session.

SCENE_NODES_JS = "() => Object.keys(window.__viserSceneTree.getState())"


def look_at_site(app) -> None:
    """Every browser's camera high over the site's south-east, at the target."""
    for client in app.server.get_clients().values():
        client.camera.position = (260.0, -340.0, 260.0)
        client.camera.look_at = (0.0, 0.0, 0.0)


def still_canvas(page: Page, name: str) -> np.ndarray:
    """The scene canvas's pixels by a page screenshot clipped to it: an element screenshot
    waits for the canvas to be "stable", which a software renderer under load (2 cores at a
    load of 10) did not reach in 20 s."""
    box = scene_canvas(page).bounding_box()
    png = page.screenshot(path=str(SCREENSHOTS / f"{name}.png"), clip=box)
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)


def test_a_dem_and_obstacles_uploaded_in_the_browser_are_drawn(operator_viewer, tmp_path):
    from site_files import dem_tiff, obstacles_bytes

    from viewer.panels.handles import set_value

    app, service, page = operator_viewer
    # A still scene: no background re-plan of the site's changes, no animation.
    tick(page, "Re-plan on change", False)
    if app.player.playback.playing:
        app.player.toggle()
    dismiss_notifications(page)
    look_at_site(app)
    time.sleep(1.5)
    plane = still_canvas(page, "viewer-site-before")

    open_folder_of(page, "Site (DEM and obstacles)", "Upload DEM (GeoTIFF)")
    (tmp_path / "hill.tif").write_bytes(dem_tiff())
    (tmp_path / "site.geojson").write_bytes(obstacles_bytes())
    page.locator('input[type=file][accept="image/tiff"]').set_input_files(tmp_path / "hill.tif")
    wait_until(lambda: app.site_panel.info is not None, "the DEM was not stored")
    page.locator('input[type=file][accept="application/geo+json"]').set_input_files(
        tmp_path / "site.geojson"
    )
    wait_until(lambda: app.site_panel.placed is not None, "the obstacles were not placed")
    assert app.controls.request().environment.terrain.dem_id == app.site_panel.info.id
    page.get_by_text("3 obstacles from site.geojson").first.wait_for(timeout=20_000)

    # The browser's own scene holds the DEM's parts and every obstacle; the plane is gone.
    wanted = {
        "/site/dem/mesh",
        "/site/dem/contours",
        "/site/dem/graticule",
        "/site/obstacles/prism0",
        "/site/obstacles/wire0",
        "/site/obstacles/no_fly0",
    }
    wait_until(lambda: wanted <= set(page.evaluate(SCENE_NODES_JS)), "the site is not drawn")
    assert "/site/terrain" not in page.evaluate(SCENE_NODES_JS)
    notices = page.locator(".mantine-Notification-root").all_inner_texts()
    assert not [n for n in notices if "refused" in n or "not loaded" in n], notices
    look_at_site(app)
    time.sleep(2.0)  # the mesh's GLB decoded, a few frames
    site = still_canvas(page, "viewer-site-dem")

    # The plane was one lit colour over most of the picture; the hillshaded DEM is not.
    colours, counts = np.unique(plane.reshape(-1, 3) // 8, axis=0, return_counts=True)
    flat = colours[np.argmax(counts)] * 8 + 4
    near_flat = lambda img: float((np.abs(img - flat).max(axis=-1) <= 10).mean())  # noqa: E731
    assert near_flat(plane) > 0.2, "the plane should fill the view before the DEM"
    assert near_flat(site) < 0.5 * near_flat(plane), (near_flat(site), near_flat(plane))
    changed = float((np.abs(site - plane).max(axis=-1) > 20).mean())
    assert changed > 0.2, changed
    # The no-fly wall's red is on screen (translucent over the ground).
    reds = (site[..., 0] > 150) & (site[..., 1] < 120) & (site[..., 2] < 120)
    assert reds.sum() > 200, int(reds.sum())

    # Back to the plane for whatever runs after.
    set_value(app.site_panel.use_dem, False)
    wait_until(lambda: "/site/dem/mesh" not in page.evaluate(SCENE_NODES_JS), "DEM still drawn")
