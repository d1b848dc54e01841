"""The demo on an empty solver cache: how long after its ready lines the first plan shows.

``python -m bench.service.bench_demo_cold [--browser] [--plans 3] [--keep-compiling]`` starts
``firedrop demo`` (the service and the viewer) on free ports with
``FIREDROP_SOLVER_CACHE`` pointing at an empty directory, as on a fresh clone, and waits
for its two ready lines. Then it plans what the viewer's Plan button sends with the
viewer's defaults (``viewer.panels.controls.plan_request``), over REST as the viewer
does, or with ``--browser`` by pressing Plan in the viewer's page (headless Chromium,
``/usr/bin/chromium``) and waiting for the summary of the plan. ``--plans`` plans follow
each other: the first with every control at its default (what an operator's first press
of Plan sends), the others each in a wind of its own (so neither the demo's warm-up
plans nor the store answer them); then it waits for the background compile to finish
and prints:

    ready lines       after 63.3 s (solvers: 2 of 19 compiled (compiling))
    plan 1            0.17 s to answer, 0.20 s after the ready lines (...; 0.05 CPU s ...)
    compile, total    798.0 s after the demo started

The CPU seconds are those of the demo's own processes (the service, its workers and
their helpers, the viewer; not the compile) during the plan: on a shared, loaded
machine the wall time is longer, and they say what the plan costs.

Not in ``make bench``: it takes the machine's two cores for 10-15 minutes.
"""

from __future__ import annotations

import argparse
import os
import queue
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import httpx

REPO = Path(__file__).resolve().parents[2]
READY_LINE = "firedrop viewer:"
COMPILE_DONE = ("compiled solvers ready:", "background compile done", "every library for nodes")
"""Log lines that end the background compile (or say there was none to run)."""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _reader(stream, lines: queue.Queue[tuple[float, str]]) -> None:
    for raw in stream:
        lines.put((time.monotonic(), raw.rstrip()))


def start_demo(cache: Path, data: Path) -> tuple[subprocess.Popen, str, str, queue.Queue]:
    port, viewer_port = free_port(), free_port()
    env = {
        **os.environ,
        "FIREDROP_SOLVER_CACHE": str(cache),
        "FIREDROP_DATA_DIR": str(data),
        "PYTHONUNBUFFERED": "1",
    }
    process = subprocess.Popen(
        [sys.executable, "-m", "firedrop", "demo", "--port", str(port)]
        + ["--viewer-port", str(viewer_port)],
        cwd=REPO,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    lines: queue.Queue[tuple[float, str]] = queue.Queue()
    threading.Thread(target=_reader, args=(process.stdout, lines), daemon=True).start()
    return process, f"http://127.0.0.1:{port}", f"http://127.0.0.1:{viewer_port}", lines


def wait_for_line(lines: queue.Queue, needles: tuple[str, ...], timeout_s: float, log) -> float:
    """The time the first line holding one of ``needles`` came; every line goes to ``log``."""
    give_up = time.monotonic() + timeout_s
    while time.monotonic() < give_up:
        try:
            at, line = lines.get(timeout=1.0)
        except queue.Empty:
            continue
        log.write(line + "\n")
        if any(needle in line for needle in needles):
            return at
    raise SystemExit(f"bench_demo_cold: none of {needles} after {timeout_s:.0f} s")


def _processes() -> dict[int, tuple[int, float, str]]:
    """pid -> (parent pid, CPU seconds so far, command line), from /proc."""
    tick = os.sysconf("SC_CLK_TCK")
    found = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2 :].split()
        found[int(entry.name)] = (
            int(fields[1]),
            (int(fields[11]) + int(fields[12])) / tick,
            cmdline,
        )
    return found


def planning_cpu_s(root: int) -> float:
    """CPU seconds used so far by ``root``'s process tree but the background compile's: the
    service, its workers and their helpers, the viewer (what a plan costs, whatever else
    the machine runs)."""
    table = _processes()
    children: dict[int, list[int]] = {}
    for pid, (parent, _, _) in table.items():
        children.setdefault(parent, []).append(pid)
    total, todo = 0.0, [root]
    while todo:
        pid = todo.pop()
        if pid not in table or "compile-solvers" in table[pid][2]:
            continue
        total += table[pid][1]
        todo += children.get(pid, [])
    return total


def viewer_request(wind_mps: float):
    """What the viewer's Plan button sends with its defaults, at ``wind_mps``."""
    import dataclasses

    from viewer.panels.controls import ControlValues, plan_request

    values = dataclasses.replace(ControlValues(), wind_speed_mps=wind_mps)
    return plan_request(values), values.deadline_s


def plan_over_rest(service: str, wind_mps: float) -> tuple[float, str]:
    from firedrop.client import FiredropClient

    request, deadline_s = viewer_request(wind_mps)  # imported before the ready lines
    with FiredropClient(service, timeout=120.0) as client:
        started = time.monotonic()
        plan = client.plan(request, deadline_s=deadline_s)
        took = time.monotonic() - started
    omitted = ", ".join(o.part for o in plan.omitted) or "nothing"
    return took, f"{plan.status}, solve {plan.solver.wall_ms / 1e3:.2f} s, omitted {omitted}"


class BrowserPlanner:
    """Presses Plan in the viewer's page and waits for a new plan's summary."""

    def __init__(self, viewer: str) -> None:
        from playwright.sync_api import sync_playwright

        self._p = sync_playwright().start()
        self._browser = self._p.chromium.launch(
            executable_path="/usr/bin/chromium", args=["--no-sandbox", "--disable-gpu"]
        )
        self.page = self._browser.new_page(viewport={"width": 1600, "height": 1000})
        self.page.goto(viewer)
        self.page.get_by_role("button", name="Plan", exact=True).wait_for(timeout=60_000)
        self.page.get_by_role("checkbox", name="Re-plan on change").uncheck()

    def plan(self, wind_mps: float) -> tuple[float, str]:
        page = self.page
        box = page.locator(
            "div.mantine-Flex-root", has=page.locator("label", has_text="Wind speed")
        ).last.locator("input.mantine-NumberInput-input")
        box.first.fill(str(wind_mps))
        box.first.press("Enter")
        summary = page.locator(".firedrop-summary")
        before = summary.first.get_attribute("data-plan-id") if summary.count() else None
        started = time.monotonic()
        page.get_by_role("button", name="Plan", exact=True).click()
        while time.monotonic() < started + 120.0:
            if summary.count() and summary.first.get_attribute("data-plan-id") not in (
                None,
                before,
            ):
                return time.monotonic() - started, "shown in the viewer's summary"
            time.sleep(0.05)
        return float("nan"), "no plan shown after 120 s"

    def close(self) -> None:
        self._browser.close()
        self._p.stop()


def solvers_line(service: str) -> str:
    try:
        body = httpx.get(f"{service}/readyz", timeout=5.0).json()
    except (httpx.HTTPError, ValueError):
        return "no /readyz"
    solvers = body.get("solvers") or (body.get("readiness") or {}).get("solvers")
    if not solvers:
        return "(the service does not report its solvers)"
    return f"{solvers['compiled']} of {solvers['total']} compiled ({solvers['state']})"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--browser", action="store_true", help="press Plan in the viewer")
    parser.add_argument("--plans", type=int, default=3, help="plans after the ready lines")
    parser.add_argument(
        "--no-wait-compile", action="store_true", help="stop once the plans are done"
    )
    parser.add_argument("--log", type=Path, help="write the demo's log here")
    args = parser.parse_args(argv)
    viewer_request(0.0)  # the viewer's modules (viser) loaded now, not in a plan's time
    with tempfile.TemporaryDirectory(prefix="firedrop-cold-") as tmp:
        cache, data = Path(tmp) / "solvers", Path(tmp) / "data"
        cache.mkdir()
        log = (args.log or Path(tmp) / "demo.log").open("w")
        started = time.monotonic()
        process, service, viewer, lines = start_demo(cache, data)
        try:
            ready = wait_for_line(lines, (READY_LINE,), 1800.0, log)
            print(
                f"ready lines       after {ready - started:.1f} s "
                f"(solvers: {solvers_line(service)})",
                flush=True,
            )
            browser = BrowserPlanner(viewer) if args.browser else None
            ready_for_plans = time.monotonic()
            for k in range(args.plans):
                # The first is the viewer's default (its Plan pressed at once), the rest in
                # winds no plan had: neither the demo's warm-up nor the store answers them.
                wind = 0.0 if k == 0 else 0.25 + k
                cpu = planning_cpu_s(process.pid)
                took, what = browser.plan(wind) if browser else plan_over_rest(service, wind)
                cpu = planning_cpu_s(process.pid) - cpu
                since = time.monotonic() - ready_for_plans
                load = os.getloadavg()[0]
                print(
                    f"plan {k + 1}            {took:.2f} s to answer, {since:.2f} s after the "
                    f"ready lines ({what}; {cpu:.2f} CPU s in the demo's processes; solvers "
                    f"{solvers_line(service)}; load {load:.1f} on {os.cpu_count()} cores)",
                    flush=True,
                )
            if browser:
                browser.close()
            if not args.no_wait_compile:
                done = wait_for_line(lines, COMPILE_DONE, 3600.0, log)
                print(f"compile, total    {done - started:.1f} s after the demo started")
        finally:
            process.send_signal(signal.SIGINT)
            try:
                process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                process.kill()
            while not lines.empty():
                log.write(lines.get()[1] + "\n")
            log.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
