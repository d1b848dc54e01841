"""The ``firedrop`` command: plan, export, envelope, fly, stream, serve, view, demo.

Each subcommand imports its package only when it runs, so ``firedrop --help``
is instant and ``firedrop plan`` does not load the web stack.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import re
import sys
from pathlib import Path
from typing import Any

from firedrop import __version__

EPILOG = """\
examples (the scenario files ship in examples/; run from the repository's root):
  firedrop plan examples/scenario.json --out-dir plans/   plan locally, one JSON per file
  firedrop plan examples/scenario.json --server http://127.0.0.1:8000
  firedrop sortie examples/sortie.json --out-dir sortie/   drops along a fire line, 2 vehicles
  firedrop list --limit 10                                the service's newest plans
  firedrop export PLAN_ID --format mrs > drop.csv          a stored plan for the MRS loader
  firedrop export plans/scenario.json --format px4 --out drop.px4.csv
  firedrop plan examples/geodetic.json --out-dir plans/   a target on WGS84, then
  firedrop export plans/geodetic.json --format qgc --out drop.plan   its fallback mission
  firedrop stream plans/scenario.json --to udp:127.0.0.1:14550 --dry-run
  firedrop fly plans/scenario.json --connect udpout:127.0.0.1:14540 --stack px4 --report f.json
  firedrop fly PLAN_ID --connect udpout:127.0.0.1:14540 --stack px4   its report posted back
  firedrop sweep --wind 0,2,4 --slope 0,10,20 --payload 0.5,0.85   a grid (Ray, or local)
  firedrop demo                                           service and viewer on this machine
symbols (v_nd, theta_nd, T/W, CEP50, h_min, ...): docs/glossary.md
"""
DEFAULT_SERVER = os.environ.get("FIREDROP_SERVER", "http://127.0.0.1:8000")
"""The service the commands talk to unless given ``--server`` (``FIREDROP_SERVER``)."""


def _build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="firedrop",
        description="Plan aggressive payload drops for firefighting multicopters.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"firedrop {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for add in (
        _add_plan,
        _add_sortie,
        _add_export,
        _add_list,
        _add_envelope,
        _add_compile,
        _add_fly,
        _add_stream,
        _add_sweep,
        _add_serve,
        _add_view,
        _add_demo,
    ):
        add(sub)
    return parser


def _command(sub: Any, name: str, help: str, examples: str, run: Any) -> argparse.ArgumentParser:
    """A subcommand whose help shows every default and ends with examples."""
    command = sub.add_parser(
        name,
        help=help,
        description=help[0].upper() + help[1:] + ".",
        epilog="examples:\n" + examples,
        formatter_class=_HelpFormatter,
    )
    command.set_defaults(run=run)
    return command


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Defaults in the help, and the examples as written."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        if action.default in (None, False) or action.required or "default" in text:
            return text  # nothing to show, or the help says it in words
        return super()._get_help_string(action)


def _run_export(args: argparse.Namespace) -> int:
    from firedrop.stored import run_export

    return run_export(args)


def _run_list(args: argparse.Namespace) -> int:
    from firedrop.stored import run_list

    return run_list(args)


def _run_demo(args: argparse.Namespace) -> int:
    from firedrop.demo import run

    return run(args)


def _add_plan(sub: Any) -> None:
    plan = _command(
        sub,
        "plan",
        "plan the drop of one or more scenario files (JSON, as the REST request)",
        "  firedrop plan examples/scenario.json --out-dir plans/\n"
        "  firedrop plan examples/scenario.json examples/pump-slope.json --details "
        "--out-dir plans/\n"
        "  firedrop plan examples/failsafe.json --server http://127.0.0.1:8000 --deadline 20\n"
        "  firedrop plan REQ.json --dem site.tif --vertical-datum egm96\n",
        _run_plan,
    )
    plan.add_argument("files", nargs="+", type=Path, metavar="FILE")
    plan.add_argument(
        "--out-dir", type=Path, help="write one plan per input here (else the JSON to stdout)"
    )
    plan.add_argument("--server", help="plan on a firedrop service at this URL instead")
    plan.add_argument(
        "--api-key",
        default=os.environ.get("FIREDROP_API_KEY"),
        help="the service's API key (default: FIREDROP_API_KEY)",
    )
    plan.add_argument("--deadline", type=float, default=10.0, help="seconds per plan")
    plan.add_argument(
        "--details", action="store_true", help="with --out-dir: each plan's full summary too"
    )
    plan.add_argument(
        "--dem",
        type=Path,
        metavar="FILE.tif",
        help="plan over this GeoTIFF DEM instead of the plane (locally; the request needs its "
        "target's lat_deg and lon_deg)",
    )
    plan.add_argument(
        "--vertical-datum",
        choices=("ellipsoid", "egm96", "egm2008"),
        help="with --dem: its heights' datum when the file does not say (SRTM: egm96, "
        "Copernicus GLO-30: egm2008)",
    )


def _add_sortie(sub: Any) -> None:
    sortie = _command(
        sub,
        "sortie",
        "plan a sortie: drops along a fire line, several vehicles, refills (docs/sorties.md)",
        "  firedrop sortie examples/sortie.json --out-dir sortie/\n"
        "  firedrop sortie examples/sortie.json --server http://127.0.0.1:8000\n",
        _run_sortie,
    )
    sortie.add_argument("file", type=Path, metavar="FILE")
    sortie.add_argument("--out-dir", type=Path, help="write the sortie, its plans and missions")
    sortie.add_argument("--server", help="plan on a firedrop service at this URL instead")
    sortie.add_argument(
        "--api-key",
        default=os.environ.get("FIREDROP_API_KEY"),
        help="the service's API key (default: FIREDROP_API_KEY)",
    )
    sortie.add_argument("--deadline", type=float, default=10.0, help="seconds per drop's plan")
    sortie.add_argument("--workers", type=int, help="local planning processes (default: cores)")


def _run_sortie(args: argparse.Namespace) -> int:
    from firedrop.sortie_cli import run

    return run(args, _validated)


def _add_export(sub: Any) -> None:
    export = _command(
        sub,
        "export",
        "export a plan's trajectory for a flight stack or a ground station",
        "  firedrop export plans/scenario.json --format mrs --out drop.csv\n"
        "  firedrop export plans/geodetic.json --format qgc --out drop.plan   "
        "(qgc and ardupilot_waypoints need the request's target)\n"
        "  firedrop export 3f2c9a6e1b7d4e0f8a5c2b9d6e1f4a7c --format px4_setpoints "
        "--server http://gs:8000\n",
        _run_export,
    )
    export.add_argument("plan", metavar="PLAN_ID_OR_FILE", help="a plan JSON file or a plan id")
    export.add_argument(
        "--format",
        required=True,
        help="json, csv, mrs, px4, qgc, px4_setpoints, ardupilot_guided, px4_params, "
        "ardupilot_params, mrs_meta or ardupilot_waypoints (docs/service.md); qgc and "
        "ardupilot_waypoints are waypoint fallbacks that cannot fly the dive",
    )
    export.add_argument("--dt", help="sample interval, s (default: 0.2 for mrs, 0.02 otherwise)")
    export.add_argument("--vehicle", help="qgc only: the MAV_TYPE name (default hexarotor)")
    export.add_argument("--server", default=DEFAULT_SERVER, help="for a plan id")
    export.add_argument(
        "--api-key",
        default=os.environ.get("FIREDROP_API_KEY"),
        help="for a plan id: the service's API key, when it has keys (default: FIREDROP_API_KEY)",
    )
    export.add_argument("--out", type=Path, help="write here instead of stdout")


def _add_list(sub: Any) -> None:
    listing = _command(
        sub,
        "list",
        "list the service's stored plans, newest first",
        "  firedrop list\n  firedrop list --limit 5 --status optimal --server http://gs:8000\n",
        _run_list,
    )
    listing.add_argument("--server", default=DEFAULT_SERVER, help="the service's URL")
    listing.add_argument("--limit", type=int, default=20, help="how many plans (1-500)")
    listing.add_argument(
        "--status",
        choices=("optimal", "infeasible", "solver_failed"),
        help="only plans of this status",
    )


def _add_envelope(sub: Any) -> None:
    envelope = _command(
        sub,
        "envelope",
        "print the envelope figures of a scenario (eqs. 3-5)",
        "  firedrop envelope examples/scenario.json\n",
        _run_envelope,
    )
    envelope.add_argument("file", type=Path, metavar="FILE")


COMPILE_MODELS = ("immediate", "pump", "bucket")
"""The release models ``compile-solvers --model`` takes (planner.model.release.RELEASE_MODELS,
spelled out: the parser is built without importing the planner)."""


def _profile_kind(text: str) -> str:
    """A ``--wind-profile`` value: power_law, log_law or layers<K> (K the layers, 2-50)."""
    from schemas.request.site import MAX_WIND_LAYERS

    found = re.fullmatch(r"power_law|log_law|layers(\d+)", text)
    if found is None or (found.group(1) and not 2 <= int(found.group(1)) <= MAX_WIND_LAYERS):
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a wind profile model: give power_law, log_law or layers<K> "
            f"(K the profile's layers, 2 to {MAX_WIND_LAYERS}, e.g. layers3)"
        )
    return text


def _add_compile(sub: Any) -> None:
    compile_ = _command(
        sub,
        "compile-solvers",
        "compile the solvers to C and cache them (FIREDROP_SOLVER_CACHE); takes minutes",
        "  firedrop compile-solvers\n  firedrop compile-solvers --nodes 20 6 20\n"
        "  firedrop compile-solvers --model bucket\n  firedrop compile-solvers --site\n"
        "  firedrop compile-solvers --wind-profile power_law --wind-profile layers3\n",
        _run_compile,
    )
    compile_.add_argument(
        "--nodes",
        type=int,
        nargs=3,
        metavar=("APPROACH", "RELEASE", "RECOVERY"),
        default=(40, 10, 40),
        help="node counts to compile for",
    )
    compile_.add_argument(
        "--conventional",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="also the conventional drop's problems (inside the envelope; plans compare to it)",
    )
    compile_.add_argument(
        "--model",
        action="append",
        choices=COMPILE_MODELS,
        dest="models",
        help="only this release model's problems (repeat for more; default: all); "
        "the re-flight steps are always compiled",
    )
    compile_.add_argument(
        "--site",
        action=argparse.BooleanOptionalAction,
        default=False,
        help="also the problems of plans over a DEM (fixed headings carrying the corridor's "
        "ground profile; without them such plans solve on CasADi's VM, 2-3x slower)",
    )
    compile_.add_argument(
        "--wind-profile",
        action="append",
        type=_profile_kind,
        dest="profiles",
        metavar="MODEL",
        help="also the plane's problems and the re-flight steps in a wind profile of this "
        "model: power_law, log_law or layers<K> (repeat for more)",
    )


def _add_fly(sub: Any) -> None:
    fly = _command(
        sub,
        "fly",
        "fly a plan over MAVLink, closed loop: PX4 OFFBOARD or ArduPilot GUIDED (docs/flying.md)",
        "  firedrop fly plans/scenario.json --connect udpout:127.0.0.1:14540 --stack px4\n"
        "  firedrop fly PLAN_ID --server http://gs:8000 --connect /dev/ttyUSB0,921600 "
        "--stack ardupilot --report flight.json --tlog flight.tlog\n"
        "  firedrop fly plans/scenario.json --connect udpin:0.0.0.0:14540 --stack px4 --dry-run\n",
        _run_fly,
    )
    fly.add_argument("plan", metavar="PLAN", help="a plan JSON file, or a stored plan's id")
    fly.add_argument(
        "--connect", required=True, help="pymavlink URL: udpout:HOST:PORT, udpin:, tcp:, /dev/..."
    )
    fly.add_argument("--stack", required=True, choices=("px4", "ardupilot"), help="the autopilot")
    _add_fly_options(fly)


def _add_fly_options(fly: argparse.ArgumentParser) -> None:
    fly.add_argument("--report", type=Path, help="write the post-flight report (JSON) here")
    fly.add_argument("--tlog", type=Path, help="write a telemetry log of both directions here")
    fly.add_argument("--dry-run", action="store_true", help="check and print the plan, fly nothing")
    fly.add_argument("--server", default=DEFAULT_SERVER, help="for a plan id, and the report")
    fly.add_argument(
        "--post",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="post the report to the plan on --server (default: when PLAN is an id)",
    )
    fly.add_argument(
        "--api-key",
        default=os.environ.get("FIREDROP_API_KEY"),
        help="the service's API key for --post (default: FIREDROP_API_KEY)",
    )
    fly.add_argument("--role", choices=("onboard", "gcs"), default="onboard", help="heartbeat as")
    fly.add_argument("--system-id", type=int, help="default 1 (onboard) or 255 (gcs)")
    fly.add_argument("--component-id", type=int, help="default 191 (onboard) or 190 (gcs)")
    fly.add_argument("--rate-hz", type=float, default=50.0, help="setpoints per second (20-50)")
    fly.add_argument(
        "--replan-hz", type=float, default=5.0, help="most re-plans a second (0: none)"
    )
    fly.add_argument(
        "--replan-error-m", type=float, default=2.0, help="re-plan when this far off the plan"
    )
    fly.add_argument(
        "--replan-in-process",
        action="store_true",
        help="solve re-plans between setpoints, not in a child process (a loaded machine stalls)",
    )
    fly.add_argument("--open-loop", action="store_true", help="no re-plans; release on the clock")
    fly.add_argument(
        "--dem",
        type=Path,
        help="a plan over a DEM: its GeoTIFF, for the re-plans (default: the service's copy)",
    )
    fly.add_argument(
        "--vertical-datum",
        choices=("ellipsoid", "egm96", "egm2008"),
        help="with --dem: its heights' datum (default: the plan's site.vertical_datum)",
    )
    fly.add_argument("--start-tolerance-m", type=float, default=3.0, help="from the plan's start")
    fly.add_argument("--max-tracking-error-m", type=float, default=8.0, help="abort beyond this")
    fly.add_argument(
        "--feedforward-lead-s",
        type=float,
        default=0.1,
        help="send the plan's acceleration this far ahead of its clock (the tilt's lag)",
    )
    fly.add_argument(
        "--link-timeout-s", type=float, default=0.3, help="silence that is a lost link"
    )
    fly.add_argument("--connect-timeout-s", type=float, default=10.0, help="wait for the vehicle")
    fly.add_argument("--hold-s", type=float, default=2.0, help="the hold that ends a flight")


def _run_fly(args: argparse.Namespace) -> int:
    from firedrop.fly import run_fly

    return run_fly(args)


def _add_stream(sub: Any) -> None:
    stream = _command(
        sub,
        "stream",
        "fly a plan open loop over MAVLink: `fly --open-loop` with the same housekeeping",
        "  firedrop plan examples/scenario.json --out-dir plans/\n"
        "  firedrop stream plans/scenario.json --to udp:127.0.0.1:14540 --stack px4\n"
        "  firedrop stream plans/scenario.json --to udp:127.0.0.1:14550 --dry-run\n",
        _run_stream,
    )
    stream.add_argument("plan", metavar="PLAN_ID_OR_FILE", help="a plan JSON file or a plan id")
    stream.add_argument("--to", required=True, help="udp:HOST:PORT (sent to), or any pymavlink URL")
    stream.add_argument(
        "--stack", choices=("px4", "ardupilot"), default="px4", help="the autopilot"
    )
    stream.add_argument("--server", default=DEFAULT_SERVER, help="for a plan id")
    stream.add_argument("--dt", type=float, default=0.02, help="setpoint interval, s (0.02-0.05)")
    stream.add_argument("--report", type=Path, help="write the post-flight report (JSON) here")
    stream.add_argument("--dry-run", action="store_true", help="print the schedule, send nothing")


def _add_sweep(sub: Any) -> None:
    sweep = _command(
        sub,
        "sweep",
        "plan a grid of wind, slope and payload about one scenario, on Ray or local workers",
        "  firedrop sweep --wind 0,2,4 --slope 0,10,20 --payload 0.5,0.85\n"
        "  firedrop sweep examples/scenario.json --wind 0,3 --pool processes --csv sweep.csv\n"
        "  firedrop sweep --ray-address 10.0.0.5:6379 --workers 32 --wind 0,1,2,3,4,5,6\n",
        _run_sweep,
    )
    sweep.add_argument(
        "file",
        nargs="?",
        type=Path,
        metavar="FILE",
        help="base scenario (JSON, as the REST request); none: the defaults",
    )
    sweep.add_argument(
        "--wind",
        type=_values("m/s"),
        default=[0.0, 2.0, 4.0],
        help="mean wind speeds, m/s (the base's bearing)",
    )
    sweep.add_argument(
        "--slope",
        type=_values("%"),
        default=[0.0, 10.0, 20.0],
        help="terrain grades, percent (the base's uphill bearing)",
    )
    sweep.add_argument(
        "--payload", type=_values("kg"), default=[0.5, 0.85], help="payload masses, kg"
    )
    sweep.add_argument(
        "--pool",
        choices=("auto", "ray", "processes"),
        default="auto",
        help="where the plans are solved: ray, local worker processes, or auto (Ray when "
        "it is installed or --ray-address is given, else local processes)",
    )
    sweep.add_argument(
        "--ray-address",
        default=os.environ.get("FIREDROP_RAY_ADDRESS"),
        help="the Ray cluster's head, host:port (default FIREDROP_RAY_ADDRESS; none: a local Ray)",
    )
    sweep.add_argument(
        "--workers",
        type=int,
        default=None,
        help="solver workers (Ray actors: at most the cluster's CPUs); "
        "default: this machine's CPUs",
    )
    sweep.add_argument("--deadline", type=float, default=10.0, help="seconds per plan")
    sweep.add_argument("--csv", type=Path, help="also write the rows to this CSV file")


def _values(unit: str) -> Any:
    """An argparse type: comma-separated numbers, e.g. ``0,2.5,5``."""

    def parse(text: str) -> list[float]:
        try:
            values = [float(part) for part in text.split(",") if part.strip()]
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected numbers in {unit} separated by commas, e.g. 0,2,4; got {text!r}"
            ) from None
        if not values:
            raise argparse.ArgumentTypeError(f"expected at least one value in {unit}")
        return values

    return parse


def _run_sweep(args: argparse.Namespace) -> int:
    import asyncio

    from firedrop.sweep import SweepError, choose_pool, sweep, sweep_requests, table, write_csv
    from server.core.config import default_worker_count

    if args.workers is not None and not 1 <= args.workers <= 1024:
        print(f"firedrop sweep: --workers must be 1-1024 (got {args.workers})", file=sys.stderr)
        return 2
    try:
        pool, note = choose_pool(args.pool, args.ray_address)
        if note:
            print(f"firedrop sweep: {note}", file=sys.stderr)
        requests = sweep_requests(
            _read_json(args.file) if args.file else {}, args.wind, args.slope, args.payload
        )
        workers = min(args.workers or default_worker_count(), len(requests))
        rows = asyncio.run(sweep(requests, pool, workers, args.ray_address, args.deadline))
    except SweepError as exc:
        print(f"firedrop sweep: {exc}", file=sys.stderr)
        return 2
    print(table(rows))
    if args.csv:
        write_csv(rows, args.csv)
        print(f"{len(rows)} rows -> {args.csv}", file=sys.stderr)
    return 0 if all(row.status == "optimal" for row in rows) else 1


def _add_serve(sub: Any) -> None:
    serve = _command(
        sub,
        "serve",
        "run the planning service (REST; OpenAPI docs at /docs)",
        "  firedrop serve\n  FIREDROP_API_KEYS=k1,k2 firedrop serve --host 0.0.0.0\n",
        _run_serve,
    )
    serve.add_argument("--host", default="127.0.0.1", help="address to bind")
    serve.add_argument("--port", type=int, default=8000, help="port to bind")


def _add_view(sub: Any) -> None:
    view = sub.add_parser(
        "view",
        help="run the operator viewer (browser), a client of the service",
        add_help=False,  # --help is the viewer's own: its options are defined there
        prefix_chars="\0",  # every argument, options and --help among them, goes through
    )
    view.add_argument("viewer_args", nargs=argparse.REMAINDER)
    view.set_defaults(run=_run_view)


def _add_demo(sub: Any) -> None:
    command = _command(
        sub,
        "demo",
        "run the service and the viewer together on loopback; Ctrl-C stops both",
        "  firedrop demo\n  firedrop demo --port 9000 --viewer-port 9080\n",
        _run_demo,
    )
    command.add_argument("--port", type=int, default=8000, help="service port")
    command.add_argument("--viewer-port", type=int, default=8080, help="viewer port")


def _read_json(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except OSError as exc:
        raise SystemExit(f"firedrop: cannot read {path}: {exc.strerror}") from None
    except json.JSONDecodeError as exc:
        raise SystemExit(f"firedrop: {path} is not JSON: {exc}") from None


def _validated(model, path: Path):
    """``path``'s JSON validated as ``model``, or None after printing each refused field.

    The wording is ``schemas.field_errors``', the service's and the planner's.
    """
    from pydantic import ValidationError

    from schemas import field_errors

    data = _read_json(path)
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        print(f"firedrop: {path}: invalid request", file=sys.stderr)
        for err in field_errors(exc.errors(), data):
            print(f"  {err.loc}: {err.message}", file=sys.stderr)
        return None


def _run_plan(args: argparse.Namespace) -> int:
    from schemas import PlanRequest

    requests = []
    for path in args.files:
        request = _validated(PlanRequest, path)
        if request is None:
            return 2
        requests.append((path, request))

    if args.server:
        from firedrop.client import FiredropClient, PlanningError

        with FiredropClient(args.server, api_key=args.api_key) as client:
            plans = []
            for path, request in requests:
                try:
                    plans.append((path, client.plan(request, deadline_s=args.deadline)))
                except PlanningError as exc:
                    print(f"firedrop: {path}: {exc}", file=sys.stderr)
                    return 1
            outputs = [(path, plan.model_dump(mode="json")) for path, plan in plans]
    else:
        from flight.finish import finish
        from planner import Planner, ScenarioError

        try:
            planner = Planner()
        except ValueError as exc:  # a FIREDROP_* setting the planner reads
            print(f"firedrop: {exc}", file=sys.stderr)
            return 2
        dems = _local_dem(args)
        if dems is None:
            return 2
        outputs = []
        for path, request in requests:
            try:
                if dems:
                    request = _on_dem(request, next(iter(dems)))
                result = planner.plan(request, max_wall_s=args.deadline, dems=dems)
            except ScenarioError as exc:
                print(f"firedrop: {path}: {exc}", file=sys.stderr)
                return 2
            outputs.append((path, finish(result.to_dict())))

    return _report(outputs, args.out_dir, args.details)


def _local_dem(args: argparse.Namespace) -> dict[str, Any] | None:
    """``--dem``'s DEM by its id (the file's stem, made a valid id), {} without one, None
    (said on stderr) when it does not read."""
    if args.dem is None:
        return {}
    if args.server:
        print("firedrop: --dem plans locally: upload the DEM to a service", file=sys.stderr)
        return None
    from planner import DemError, read_dem

    try:
        dem = read_dem(args.dem, vertical_datum=args.vertical_datum)
    except (DemError, OSError) as exc:
        hint = " (--vertical-datum)" if getattr(exc, "loc", None) == "vertical_datum" else ""
        print(f"firedrop: {args.dem}: {exc}{hint}", file=sys.stderr)
        return None
    dem_id = re.sub(r"[^A-Za-z0-9_-]", "_", args.dem.stem)[:64] or "dem"
    return {dem_id: dem}


def _on_dem(request: Any, dem_id: str) -> Any:
    """``request`` with its ground the DEM ``dem_id`` (``environment.terrain.dem_id``),
    validated again: a target without ``alt_m`` then stands on the DEM's ground."""
    from pydantic import ValidationError

    from planner import ScenarioError

    data = request.model_dump(mode="json", exclude_unset=True)
    data.setdefault("environment", {}).setdefault("terrain", {})["dem_id"] = dem_id
    try:
        return type(request).model_validate(data)
    except ValidationError as exc:  # e.g. a terrain plane given beside --dem
        error = exc.errors()[0]
        loc = ".".join(str(part) for part in error["loc"]) or "request"
        raise ScenarioError(loc, f"with --dem: {error['msg']}", None, None) from None


def _report(outputs: list[tuple[Path, dict]], out_dir: Path | None, details: bool) -> int:
    """Write or print each plan; one line per plan for the crew; 1 if any is not optimal.

    With ``out_dir`` stdout is one line per plan with the path written (the
    full summary too with ``details``); without it stdout is the plan's JSON
    (a pipe's) and the crew reads the line and the summary on stderr.
    """
    from firedrop.summary import plan_line, plan_summary

    failed = False
    for path, plan in outputs:
        text = json.dumps(plan, indent=2)
        if out_dir:
            out_dir.mkdir(parents=True, exist_ok=True)
            written = out_dir / path.name
            written.write_text(text + "\n")
            print(f"{plan_line(str(path), plan)} -> {written}", flush=True)
            if details:
                print(plan_summary(str(path), plan))
        else:
            print(text)
            print(plan_line(str(path), plan), file=sys.stderr)
            print(plan_summary(str(path), plan), file=sys.stderr)
        failed = failed or plan["status"] != "optimal"
    return 1 if failed else 0


def _run_envelope(args: argparse.Namespace) -> int:
    from planner import envelope_dict
    from schemas import PlanRequest

    request = _validated(PlanRequest, args.file)
    if request is None:
        return 2
    figures = envelope_dict(request.vehicle, request.payload.mass_kg)
    print(f"usable thrust      {figures['usable_thrust_n']:8.2f} N")
    for name in ("loaded", "unloaded"):
        f = figures[name]
        theta = "-" if f["theta_nd_deg"] is None else f"{f['theta_nd_deg']:.1f} deg"
        v_nd = "-" if f["v_nd_mps"] is None else f"{f['v_nd_mps']:.2f} m/s"
        print(
            f"{name:9s} m={f['mass_kg']:.3f} kg  T/W={f['thrust_to_weight']:.3f}  "
            f"theta_nd={theta}  v_nd={v_nd}  v_max={f['v_max_mps']:.2f} m/s"
        )
    print(figures["note"])
    return 0


def _run_compile(args: argparse.Namespace) -> int:
    from planner.compiled.compile_all import compile_missing
    from planner.model.release import RELEASE_MODELS
    from planner.model.scenario import Nodes

    models = tuple(args.models or RELEASE_MODELS)
    try:
        compile_missing(
            Nodes(*args.nodes),
            lambda line: print(line, flush=True),
            args.conventional,
            models,
            site=args.site,
            profiles=tuple(dict.fromkeys(args.profiles or ())),
        )
    except KeyboardInterrupt:
        # What was compiled is kept (each library lands whole); the next run goes on.
        print("compile-solvers stopped; the libraries compiled so far are kept", flush=True)
        return 130
    return 0


def _run_stream(args: argparse.Namespace) -> int:
    """``fly --open-loop``: the executor's housekeeping (MAVLink 2, heartbeat, pre-stream,
    mode switch on ACK, hold, hand-back) without re-plans, the release on the plan's clock."""
    if not args.dry_run and importlib.util.find_spec("pymavlink") is None:
        # A dependency of firedrop; only an install with --no-deps lacks it.
        print(
            "firedrop: streaming needs pymavlink, which this install lacks: "
            "pip install 'pymavlink>=2.4.40' (or reinstall firedrop with its dependencies)",
            file=sys.stderr,
        )
        return 2
    from firedrop.fly import load_plan, run_fly

    if args.dry_run:
        from flight.executor.stream import schedule

        try:
            sent = schedule(load_plan(args.plan, args.server), args.dt)
        except (ValueError, KeyError) as exc:
            print(f"firedrop: cannot stream {args.plan}: {exc}", file=sys.stderr)
            return 2
        for at, name, fields in sent:
            print(f"{at:8.3f} {name} {json.dumps(fields)}")
        print(f"firedrop: {len(sent)} messages planned", file=sys.stderr)
        return 0
    to = "udpout:" + args.to[4:] if args.to.startswith("udp:") else args.to
    fly = _build_parser().parse_args(["fly", args.plan, "--connect", to, "--stack", args.stack])
    fly.open_loop, fly.server, fly.report = True, args.server, args.report
    fly.rate_hz = min(max(1.0 / args.dt, 20.0), 50.0)
    return run_fly(fly)


def _run_serve(args: argparse.Namespace) -> int:
    if os.environ.get("FIREDROP_POOL") == "ray":
        from server.pool.base import PoolBroken
        from server.pool.ray_pool import import_ray

        try:
            import_ray()  # Before anything starts: a missing extra is a sentence, not a trace.
        except PoolBroken as exc:
            print(f"firedrop serve: {exc}", file=sys.stderr)
            return 2
    from server.main import run

    return run(host=args.host, port=args.port)


def _run_view(args: argparse.Namespace) -> int:
    """Become ``python -m viewer`` with this command's arguments: the viewer defines its
    options and makes its checks, and the command line never imports it."""
    env = {**os.environ, "FIREDROP_VIEWER_PROG": "firedrop view"}
    sys.stdout.flush()
    sys.stderr.flush()
    os.execve(sys.executable, [sys.executable, "-m", "viewer", *args.viewer_args], env)
    return 0  # not reached: execve replaces this process


def main(argv: list[str] | None = None) -> int:
    args = _build_parser().parse_args(argv)
    return args.run(args)


if __name__ == "__main__":
    raise SystemExit(main())
