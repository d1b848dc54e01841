"""Take the README's screenshot of a running viewer: ``python -m viewer.screenshot``.

Drives the page in headless Chromium (Debian's ``/usr/bin/chromium``, through
playwright, a test dependency) to a scene (by default the paper's Fig. 7:
terrain of 50 % rising to the north, wind from 135°), then plans, stops the animation just
after the release so the payload is in the air, and saves the page. ``--tab Plots`` shows
the charts with their now line; ``--compare`` plans again in a stronger wind and shows
the Compare tab scrolled to the A/B overlay.

Example::

    firedrop serve --port 8000 &
    firedrop view --server http://127.0.0.1:8000 --port 8080 &
    python -m viewer.screenshot --viewer http://127.0.0.1:8080 --out docs/img/viewer.png
"""

from __future__ import annotations

import argparse
import re
import time
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]


def _row_input(page, label: str):
    row = page.locator("div.mantine-Flex-root", has=page.locator("label", has_text=label)).last
    return row.locator("input.mantine-NumberInput-input").first


def _type(page, label: str, value: float) -> None:
    box = _row_input(page, label)
    box.fill(str(value))
    box.press("Enter")


def _plan(page) -> float:
    """Press Plan, wait for the new plan's summary; return its release time (s)."""
    summary = page.locator("table.firedrop-summary")
    before = summary.first.get_attribute("data-plan-id") if summary.count() else None
    page.get_by_role("button", name="Plan", exact=True).click()
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if summary.count() and summary.first.get_attribute("data-plan-id") not in (None, before):
            break
        time.sleep(0.3)
    rows = dict(
        line.split("\t", 1) for line in summary.first.inner_text().splitlines() if "\t" in line
    )
    # "t_rel 3.50 s": the number after the symbol.
    return float(re.findall(r"[-+]?\d+\.\d+", rows["Release time"])[0])


def _pause_after(page, release_s: float) -> None:
    """Paused, then scrubbed: the payload just left, on its arc. (Pause first: a playing
    clock rewrites the time box while it is being typed in.)"""
    page.get_by_role("button", name="Pause").click()
    _type(page, "Time (s)", round(release_s + 0.35, 1))


def take(
    viewer_url: str,
    out: Path,
    scene: dict[str, float],
    release_model: str = "immediate",
    width: int = 1600,
    height: int = 1000,
    tab: str = "Summary",
    compare: bool = False,
) -> None:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": width, "height": height})
        page.goto(viewer_url)
        page.get_by_role("button", name="Plan", exact=True).wait_for(timeout=60_000)
        page.get_by_role("checkbox", name="Re-plan on change").uncheck()
        # The service's longest deadline: a loaded machine misses the default 10 s.
        page.get_by_text("Solver", exact=True).first.click()
        _type(page, "Deadline (s)", 30.0)
        for label, value in scene.items():
            _type(page, label, value)
        if release_model != "immediate":
            page.get_by_label("Release model").click()
            page.get_by_role("option", name=release_model).click()
        release_s = _plan(page)
        if compare:
            _type(page, "Wind speed", scene.get("Wind speed", 0.0) + 3.0)
            release_s = _plan(page)
            tab = "Compare"
        _pause_after(page, release_s)
        page.get_by_role("tab", name=tab).click()
        if compare:
            # The overlay is drawn anew when a plan arrives: take the chart that stays.
            time.sleep(2.0)
            overlay = page.locator(".u-title", has_text="A and B").first
            overlay.wait_for(timeout=30_000)
            overlay.scroll_into_view_if_needed()
        for button in page.locator(".mantine-Notification-root button").all():
            if button.is_visible():
                button.click()
        time.sleep(1.5)
        out.parent.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(out))
        browser.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--viewer", default="http://127.0.0.1:8080")
    parser.add_argument("--out", type=Path, default=Path("docs/img/viewer.png"))
    parser.add_argument("--grade", type=float, default=50.0, help="terrain grade, percent")
    parser.add_argument("--uphill", type=float, default=0.0, help="uphill bearing, degrees")
    parser.add_argument("--wind", type=float, default=3.0, help="wind speed, m/s")
    parser.add_argument("--wind-from", type=float, default=135.0, help="wind from, degrees")
    parser.add_argument("--release", default="immediate", choices=("immediate", "pump", "bucket"))
    parser.add_argument("--tab", default="Summary", choices=("Summary", "Plots", "Compare"))
    parser.add_argument(
        "--compare", action="store_true", help="plan again 3 m/s windier and show the A/B overlay"
    )
    args = parser.parse_args()
    scene = {
        "Terrain grade": args.grade,
        "Uphill bearing": args.uphill,
        "Wind from": args.wind_from,
        "Wind speed": args.wind,
    }
    take(args.viewer, args.out, scene, args.release, tab=args.tab, compare=args.compare)
    print(f"saved {args.out}")


if __name__ == "__main__":
    main()
