"""A parameter sweep: one base scenario planned over a grid of wind, slope and payload.

``sweep_requests`` makes the grid's requests (each validated as the service
validates a request), ``run_sweep`` plans them on any ``SolverPool`` (the Ray
pool, to use a cluster, or the local process pool) and ``Row`` is one point's
result; ``table`` and ``write_csv`` print them. The command is ``firedrop sweep``.
"""

from __future__ import annotations

import asyncio
import copy
import csv
import itertools
import math
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from server.pool.base import PoolError, SolverPool, SolveTask


class SweepError(ValueError):
    """A sweep that cannot run as asked; the text says what to change."""


@dataclass(frozen=True)
class Point:
    """One point of the grid: mean wind (m/s), terrain grade (%), payload mass (kg)."""

    wind_mps: float
    slope_percent: float
    payload_kg: float


@dataclass(frozen=True)
class Row:
    """A point's plan in brief; NaN where the plan has no such figure."""

    wind_mps: float
    slope_percent: float
    payload_kg: float
    status: str
    heading_deg: float
    release_east_m: float
    release_north_m: float
    release_up_m: float
    miss_m: float
    clearance_m: float
    cost: float
    solve_s: float
    reason: str = ""


COLUMNS = (
    ("wind m/s", "wind_mps", "{:.1f}"),
    ("slope %", "slope_percent", "{:.1f}"),
    ("payload kg", "payload_kg", "{:.2f}"),
    ("status", "status", "{}"),
    ("heading deg", "heading_deg", "{:.1f}"),
    ("release E,N,U m", None, ""),
    ("miss m", "miss_m", "{:.2f}"),
    ("clearance m", "clearance_m", "{:.2f}"),
    ("cost", "cost", "{:.2f}"),
    ("solve s", "solve_s", "{:.2f}"),
)
"""The printed table: heading, format of each column (the release point is three figures)."""


def sweep_requests(
    base: dict[str, Any], winds: Sequence[float], slopes: Sequence[float], payloads: Sequence[float]
) -> list[tuple[Point, dict[str, Any]]]:
    """The grid's requests: ``base`` with each point's wind speed, grade and payload mass.

    The wind keeps the base's bearing, the terrain its uphill bearing. Risk is off
    (``risk.samples`` 0) unless the base asks for it: a sweep compares plans, and
    the Monte Carlo would be most of its time. Raises ``SweepError`` naming the
    first point and field the service would refuse.
    """
    from pydantic import ValidationError

    from schemas import PlanRequest, field_errors

    for name, values in (("--wind", winds), ("--slope", slopes), ("--payload", payloads)):
        if not values:
            raise SweepError(f"{name} needs at least one value")
    out = []
    for wind, slope, payload in itertools.product(winds, slopes, payloads):
        request = copy.deepcopy(base)
        request.setdefault("risk", {"samples": 0})
        request.setdefault("payload", {})["mass_kg"] = payload
        environment = request.setdefault("environment", {})
        environment.setdefault("wind", {})["speed_mps"] = wind
        environment.setdefault("terrain", {})["grade_percent"] = slope
        try:
            checked = PlanRequest.model_validate(request)
        except ValidationError as exc:
            first = field_errors(exc.errors(), request)[0]
            raise SweepError(
                f"wind {wind:g} m/s, slope {slope:g} %, payload {payload:g} kg: "
                f"{first.loc}: {first.message}"
            ) from None
        out.append((Point(wind, slope, payload), checked.model_dump(mode="json")))
    return out


async def run_sweep(
    pool: SolverPool, requests: list[tuple[Point, dict[str, Any]]], deadline_s: float
) -> list[Row]:
    """Plan every request on ``pool`` at once (its queue must hold them all), in grid order."""
    ids = [pool.submit(SolveTask("plan", {"request": r}, deadline_s)) for _, r in requests]
    answers = await asyncio.gather(*(pool.result(i) for i in ids), return_exceptions=True)
    rows = []
    for (point, _), answer in zip(requests, answers, strict=True):
        if isinstance(answer, PoolError):
            rows.append(_failed(point, type(answer).__name__, str(answer)))
        elif isinstance(answer, BaseException):
            raise answer
        else:
            rows.append(row_of(point, answer.plan, answer.solve_ms / 1e3))
    return rows


def row_of(point: Point, plan: dict[str, Any], solve_s: float) -> Row:
    """The table's figures of one plan (a ``schemas.Plan`` as a dict)."""
    if plan["status"] != "optimal":
        return _failed(point, plan["status"], str(plan.get("reason") or ""), solve_s)
    east, north, up = plan["release"]["position_m"]
    check = plan.get("verification") or {}
    return Row(
        point.wind_mps,
        point.slope_percent,
        point.payload_kg,
        status="optimal",
        heading_deg=plan["heading_deg"],
        release_east_m=east,
        release_north_m=north,
        release_up_m=up,
        miss_m=check.get("miss_distance_m", math.nan),
        clearance_m=check.get("min_clearance_m", math.nan),
        cost=(plan.get("cost") or {}).get("total", math.nan),
        solve_s=solve_s,
    )


def _failed(point: Point, status: str, reason: str, solve_s: float = math.nan) -> Row:
    nan = math.nan
    return Row(
        point.wind_mps,
        point.slope_percent,
        point.payload_kg,
        status,
        nan,
        nan,
        nan,
        nan,
        nan,
        nan,
        nan,
        solve_s,
        reason,
    )


def table(rows: list[Row]) -> str:
    """The rows as an aligned text table, one line per point, reasons below it."""
    cells = [[heading for heading, _, _ in COLUMNS]] + [_cells(row) for row in rows]
    widths = [max(len(line[i]) for line in cells) for i in range(len(COLUMNS))]
    lines = ["  ".join(c.rjust(w) for c, w in zip(line, widths, strict=True)) for line in cells]
    notes = [
        f"  wind {r.wind_mps:g}, slope {r.slope_percent:g}, payload {r.payload_kg:g}: {r.reason}"
        for r in rows
        if r.reason
    ]
    return "\n".join(lines + notes)


def _cells(row: Row) -> list[str]:
    """A row's printed cells; "-" for a figure the plan has not."""
    line = []
    for _, field, form in COLUMNS:
        if field is None:
            point = (row.release_east_m, row.release_north_m, row.release_up_m)
            line.append("-" if math.isnan(point[0]) else "{:.1f},{:.1f},{:.1f}".format(*point))
            continue
        value = getattr(row, field)
        missing = isinstance(value, float) and math.isnan(value)
        line.append("-" if missing else form.format(value))
    return line


def write_csv(rows: list[Row], path: Path) -> None:
    """One line per point with every figure of ``Row`` (a header row first)."""
    with path.open("w", newline="") as out:
        writer = csv.DictWriter(out, fieldnames=list(Row.__dataclass_fields__))
        writer.writeheader()
        writer.writerows(asdict(row) for row in rows)


async def wait_for_a_worker(pool: SolverPool, timeout_s: float) -> None:
    """Until one worker has its solvers; ``SweepError`` with the pool's own words if none does."""
    give_up = time.monotonic() + timeout_s
    while pool.workers_ready() == 0:
        status = pool.status()
        if time.monotonic() > give_up or (
            status.workers and not status.ready and all(w.state == "failed" for w in status.workers)
        ):
            raise SweepError(f"no solver worker is ready after {timeout_s:g} s: {status.detail}")
        await asyncio.sleep(0.2)


RAY_NOT_INSTALLED = (
    "--pool ray needs Ray, which this install lacks (make demo installs the service and "
    "the viewer only): pip install 'firedrop[ray]' (make install has it), or plan on "
    "local worker processes with --pool processes"
)


def ray_installed() -> bool:
    """Whether ``import ray`` would work, without importing it (a second or more)."""
    import importlib.util

    return importlib.util.find_spec("ray") is not None


def choose_pool(kind: str, ray_address: str | None) -> tuple[str, str | None]:
    """The pool to plan on for ``--pool kind`` and a note for the operator, or
    ``SweepError`` saying what to install: ``auto`` is Ray when it is installed (or a
    cluster is named), else local worker processes."""
    if kind == "processes":
        return kind, None
    if ray_installed():
        return "ray", None
    if kind == "ray" or ray_address:
        raise SweepError(RAY_NOT_INSTALLED)
    return "processes", (
        "planning on local worker processes: Ray is not installed "
        "(pip install 'firedrop[ray]' to plan on Ray, or on a cluster with --ray-address)"
    )


def make_pool(kind: str, workers: int, queue_limit: int, ray_address: str | None) -> SolverPool:
    """The pool a sweep plans on: Ray actors (``kind`` "ray") or local worker processes."""
    if kind == "ray":
        from server.pool.ray_pool import RayPool

        return RayPool(workers, queue_limit, address=ray_address)
    from server.pool.processes import ProcessPool

    return ProcessPool(workers, queue_limit)


async def sweep(
    requests: list[tuple[Point, dict[str, Any]]],
    pool_kind: str,
    workers: int,
    ray_address: str | None,
    deadline_s: float,
    start_timeout_s: float = 300.0,
) -> list[Row]:
    """Start a pool whose queue holds the whole grid, plan it, stop the pool."""
    pool = make_pool(pool_kind, workers, len(requests), ray_address)
    await pool.start()
    try:
        await wait_for_a_worker(pool, start_timeout_s)
        return await run_sweep(pool, requests, deadline_s)
    finally:
        await pool.close()
