"""``firedrop export`` and ``firedrop list``: plans read from a file or from the service.

A plan file is exported on this machine with the service's own code
(``flight.exports``), so the text is the same as ``GET
/v1/plans/{id}/trajectory`` gives; a plan id is asked of the service. A bad
``--format`` or ``--dt`` is refused with the service's words
(``schemas.field_errors``) before anything is computed or sent.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, Field, ValidationError

MAX_DT_S = 10.0
"""The trajectory route's largest ``dt``."""


def _export_query(fmt: str, dt: str | None) -> Any:
    """``--format`` and ``--dt`` checked as the trajectory route checks them, or None."""
    from flight.exports import FORMATS
    from flight.samples import MIN_DT_S
    from schemas import field_errors

    # Not strict: the command line, like a query string, gives text.
    class ExportQuery(BaseModel):
        format: Literal[FORMATS]  # type: ignore[valid-type]
        dt: float | None = Field(None, ge=MIN_DT_S, le=MAX_DT_S)

    given = {"format": fmt, "dt": dt}
    try:
        return ExportQuery.model_validate(given)
    except ValidationError as exc:
        print("firedrop export: invalid request", file=sys.stderr)
        for err in field_errors(exc.errors(), given):
            print(f"  {err.loc}: {err.message}", file=sys.stderr)
        return None


def _local_export(path: Path, fmt: str, dt: float | None, vehicle: str | None) -> str:
    from flight.exports import export
    from flight.samples import ExportError
    from server.core.config import Settings

    try:
        plan = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise SystemExit(f"firedrop export: cannot read the plan {path}: {exc}") from None
    step = dt if dt is not None else (0.2 if fmt in ("mrs", "mrs_meta") else 0.02)
    try:
        return export(plan, fmt, step, Settings().max_export_samples, vehicle=vehicle)
    except ExportError as exc:
        # The error's text is "<loc>: <message>" already.
        raise SystemExit(f"firedrop export: {path}: {exc}") from None


def run_export(args: argparse.Namespace) -> int:
    query = _export_query(args.format, args.dt)
    if query is None:
        return 2
    path = Path(args.plan)
    if path.is_file():
        text = _local_export(path, query.format, query.dt, args.vehicle)
    else:
        from firedrop.client import FiredropClient, PlanningError

        try:
            with FiredropClient(args.server, api_key=args.api_key) as client:
                text = client.trajectory(args.plan, query.format, query.dt, args.vehicle)
        except PlanningError as exc:
            print(f"firedrop export: {args.plan}: {exc}", file=sys.stderr)
            return 1
    if args.out:
        args.out.write_text(text)
        print(
            f"firedrop export: wrote {args.out} ({args.format}, {len(text)} bytes)", file=sys.stderr
        )
    else:
        sys.stdout.write(text)
    return 0


def _row(item: Any) -> str:
    heading = "-" if item.heading_deg is None else f"{item.heading_deg:5.1f}"
    miss = "-" if item.miss_distance_m is None else f"{item.miss_distance_m:.2f}"
    created = item.created_at.strftime("%Y-%m-%d %H:%M:%S")
    return (
        f"{item.id}  {created}  {item.status:13s} {item.release_model:9s} {heading:>7s} "
        f"{miss:>7s} {item.wall_ms / 1e3:7.2f}"
    )


def run_list(args: argparse.Namespace) -> int:
    from firedrop.client import FiredropClient, PlanningError

    try:
        with FiredropClient(args.server) as client:
            page = client.list_plans(limit=args.limit, status=args.status)
    except PlanningError as exc:
        print(f"firedrop list: {exc}", file=sys.stderr)
        return 1
    print(
        f"{'id':32s}  {'created (UTC)':19s}  {'status':13s} {'release':9s} "
        f"{'heading':>7s} {'miss m':>7s} {'solve s':>7s}"
    )
    for item in page.items:
        print(_row(item))
    if page.next_cursor:
        print(f"(more: --limit {min(500, args.limit * 2)})", file=sys.stderr)
    return 0
