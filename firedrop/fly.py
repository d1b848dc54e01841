"""``firedrop fly``: a plan flown over MAVLink by the closed-loop executor (flight/mavlink).

Exit status: 0 flown, 1 aborted (after a hold and the mode handed back), 2 refused
before anything moved (a bad plan, URL or option, no vehicle, a failed check).

The report goes back to the service (``POST /v1/plans/{id}/flights``) when the plan came
from it (PLAN an id), or with ``--post``; ``--no-post`` keeps it local. A failed post
changes no exit status: it is said on stderr, and the report is kept in the ``--report``
file (or, without one, in ``firedrop-flight-<plan id>-<time>.json`` here).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

EXIT_FLOWN, EXIT_ABORTED, EXIT_REFUSED = 0, 1, 2


def load_plan(source: str, server: str) -> dict[str, Any]:
    """A plan file's JSON, or the stored plan of that id on ``server``."""
    path = Path(source)
    if path.exists():
        try:
            return json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise SystemExit(f"firedrop: cannot read the plan {path}: {exc}") from None
    from firedrop.client import FiredropClient

    with FiredropClient(server) as client:
        try:
            return client.get_plan(source).model_dump(mode="json")
        except Exception as exc:  # noqa: BLE001 - any client failure, said in words
            raise SystemExit(f"firedrop: no plan file {source!r} and {server}: {exc}") from None


def options_of(args: argparse.Namespace) -> Any:
    from flight.mavlink.options import FlyOptions

    return FlyOptions(
        stack=args.stack,
        role=args.role,
        system_id=args.system_id,
        component_id=args.component_id,
        rate_hz=args.rate_hz,
        replan_hz=0.0 if args.open_loop else args.replan_hz,
        replan_error_m=args.replan_error_m,
        replan_in_process=args.replan_in_process,
        start_tolerance_m=args.start_tolerance_m,
        max_tracking_error_m=args.max_tracking_error_m,
        feedforward_lead_s=args.feedforward_lead_s,
        link_timeout_s=args.link_timeout_s,
        connect_timeout_s=args.connect_timeout_s,
        hold_s=args.hold_s,
        open_loop=args.open_loop,
        tlog=args.tlog,
    )


def run_fly(args: argparse.Namespace) -> int:
    from flight.executor.executor import Executor, Refused
    from flight.mavlink.connection import LinkError, check_url

    plan = load_plan(args.plan, args.server)
    from_service = not Path(args.plan).exists()
    options = options_of(args)
    try:
        options.check()
        if args.dry_run:
            return dry_run(plan, options)
        check_url(args.connect)
        replanner = _replanner(options, plan, args, from_service)
        executor = Executor(plan, args.connect, options, replanner)
    except (Refused, LinkError, ValueError) as exc:
        problems = getattr(exc, "reasons", None) or [str(exc)]
        return _refused(problems)
    executor.operator.install()
    try:
        report = executor.run()
    finally:
        executor.operator.uninstall()
        if replanner is not None:
            replanner.close()
    if args.report:
        report.write(args.report)
    print(summary(report, args.report), file=sys.stderr)
    post = getattr(args, "post", None)
    if post or (post is None and from_service):
        post_report(report, args)
    return {"flown": EXIT_FLOWN, "aborted": EXIT_ABORTED}.get(report.outcome, EXIT_REFUSED)


def post_report(report: Any, args: argparse.Namespace) -> bool:
    """Post ``report`` to its plan on ``args.server``; on failure say so and keep it in a file."""
    from firedrop.client import FiredropClient

    plan_id = report.plan_id
    try:
        if not plan_id:
            raise ValueError("the plan has no id: it was never stored on a service")
        with FiredropClient(args.server, api_key=getattr(args, "api_key", None)) as client:
            stored = client.post_flight(plan_id, report.posted())
    except Exception as exc:  # noqa: BLE001 - any failure of the post, said in words
        kept = args.report or Path(
            f"firedrop-flight-{plan_id or 'unstored'}-{int(time.time())}.json"
        )
        if not args.report:
            report.write(kept)
        print(
            f"firedrop fly: the report was not posted to {args.server}: {exc}; "
            f"it is kept in {kept}",
            file=sys.stderr,
        )
        return False
    where = f"{args.server.rstrip('/')}/v1/plans/{plan_id}/flights/{stored.id}"
    print(f"firedrop fly: report posted -> {where}", file=sys.stderr)
    return True


def _replanner(options: Any, plan: dict, args: argparse.Namespace, from_service: bool) -> Any:
    if options.open_loop or options.replan_hz <= 0:
        return None
    from firedrop.fly_dem import plan_dems
    from flight.executor.replanning import Replanner, ReplanWorker, read_dems

    dems = plan_dems(plan, args, from_service)
    if options.replan_in_process:
        from planner import Planner

        return Replanner(Planner(helper=False), options.replan_hz, dems=read_dems(dems))
    return ReplanWorker(options.replan_hz, dems=dems)


def _refused(problems: list[str]) -> int:
    print("firedrop fly: refused:", file=sys.stderr)
    for problem in problems:
        print(f"  {problem}", file=sys.stderr)
    return EXIT_REFUSED


def summary(report: Any, path: Path | None) -> str:
    """One line for the crew, and the reasons below it."""
    r = report.release
    parts = [f"firedrop fly: {report.outcome} on {report.stack}"]
    if report.mode_flown:
        parts.append(f"in {report.mode_flown}, handed back {report.mode_handed_back}")
    if r.plan_time_s is not None:
        parts.append(
            f"release at {r.plan_time_s:.2f} s ({r.trigger}, {r.latency_led_s * 1e3:.0f} ms led), "
            f"predicted miss {r.predicted_miss_m:.2f} m, payload {r.payload or 'unknown'}"
        )
    if report.failsafe:
        parts.append(report.failsafe)
    line = ", ".join(parts) + (f"; report -> {path}" if path else "")
    return "\n".join([line, *(f"  {reason}" for reason in report.reasons)])


def dry_run(plan: dict[str, Any], options: Any) -> int:
    """What would be flown, about the target (the vehicle's frame needs its origin)."""
    from flight.executor.executor import plan_problems
    from flight.executor.release import latency_of
    from flight.mavlink.reference import PlanReference
    from flight.stacks.limits import flight_stack_limits

    problems = plan_problems(plan)
    if problems:
        return _refused(problems)
    ref = PlanReference(plan)
    limits = plan.get("flight_stack_limits") or flight_stack_limits(plan) or {}
    print(f"plan {plan.get('id')}: heading {plan['heading_deg']:.1f} deg, {ref.end_time:.2f} s")
    print(f"start ENU about the target {[round(float(v), 2) for v in ref.position[0]]} m")
    print(
        f"release at {ref.release_time:.3f} s, the gripper's latency {latency_of(plan):.3f} s led"
    )
    print(f"failsafe branch: {'yes' if plan.get('failsafe_trajectory') else 'no'}")
    for row in (limits.get(options.stack) or {}).get("parameters", []):
        if not row["default_suffices"]:
            name, unit = row["name"], row["unit"]
            print(f"set {name} = {row['recommended']:g} {unit} (needs {row['needed']:g})")
    print(f"{len(ref.t)} samples at {options.rate_hz:g} Hz, open loop: {options.open_loop}")
    return 0
