"""``python -m viewer``: the viewer's command line, with the checks ``firedrop view`` makes.

The viewer has no login of its own (viser has none), and anyone who reaches it
plans with its API key, so it binds loopback only unless told ``--allow-remote``,
and then warns. Without viser it says which install has it. Neither check
imports viser, nor does ``--help``: the answer is immediate.
"""

from __future__ import annotations

import argparse
import importlib.util
import ipaddress
import logging
import os
import sys

PROG_VARIABLE = "FIREDROP_VIEWER_PROG"
"""The name the help gives the command: ``firedrop view`` sets it when it hands over."""
MAX_QUIET_S = 10.0
"""Longest rest ``--replan-quiet-s`` accepts: beyond it a drag looks dead."""

EXAMPLES = """\
examples:
  {prog} --server http://127.0.0.1:8000
  ssh -L 8080:127.0.0.1:8080 field-laptop   # reach a remote viewer safely
"""
REFUSAL = (
    "firedrop viewer: refusing to serve the viewer on {host}: it has no login of its "
    "own (viser has none), and anyone who reaches it plans and deletes with its API key. "
    "Bind 127.0.0.1 and reach it through an SSH tunnel, or put it behind your own "
    "authenticating proxy and pass --allow-remote"
)
NO_VISER = (
    "firedrop viewer: the viewer needs viser, which this install lacks: "
    "pip install 'firedrop[viewer]' (the service image has no viewer: use the viewer "
    "image, `docker build --target viewer`)"
)


def is_loopback(host: str) -> bool:
    """True for 127.0.0.0/8, ::1 and ``localhost``; any other name counts as public."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def quiet_seconds(text: str) -> float:
    """``--replan-quiet-s``: seconds in 0-:data:`MAX_QUIET_S`, or a usage error."""
    try:
        seconds = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds, got {text!r}") from None
    if not 0.0 <= seconds <= MAX_QUIET_S:
        raise argparse.ArgumentTypeError(
            f"{seconds:g} s is outside 0-{MAX_QUIET_S:g} s: give a rest of at most "
            f"{MAX_QUIET_S:g} s (0 re-plans on every change)"
        )
    return seconds


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Defaults in the help, and the examples as written."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        if action.default in (None, False) or action.required or "default" in text:
            return text  # nothing to show, or the help says it in words
        return super()._get_help_string(action)


def build_parser() -> argparse.ArgumentParser:
    """The viewer's options (``firedrop view`` hands its arguments to them unchanged)."""
    prog = os.environ.get(PROG_VARIABLE) or "python -m viewer"
    parser = argparse.ArgumentParser(
        prog=prog,
        description="Run the operator viewer (browser), a client of the service.",
        epilog=EXAMPLES.format(prog=prog),
        formatter_class=_HelpFormatter,
    )
    parser.add_argument(
        "--server",
        default=os.environ.get("FIREDROP_SERVER", "http://127.0.0.1:8000"),
        help="the planning service",
    )
    parser.add_argument(
        "--host", default="127.0.0.1", help="address to bind (loopback only unless --allow-remote)"
    )
    parser.add_argument("--port", type=int, default=8080, help="port to bind")
    parser.add_argument("--api-key", help="the service's API key (default: FIREDROP_API_KEY)")
    parser.add_argument(
        "--allow-remote",
        action="store_true",
        help="bind a non-loopback address: the viewer has no login of its own, so anyone who "
        "reaches the port plans with its API key; only behind your own access control",
    )
    parser.add_argument(
        "--no-banner",
        action="store_true",
        help="no start-up line with the URL (firedrop demo prints both URLs once both are up)",
    )
    parser.add_argument(
        "--replan-quiet-s",
        type=quiet_seconds,
        help="seconds the controls must rest before a background re-plan (default 0.6); "
        "longer on a slow link",
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    """Serve the viewer until Ctrl-C or SIGTERM (0), or refuse to start (2)."""
    args = build_parser().parse_args(argv)
    if not is_loopback(args.host) and not args.allow_remote:
        print(REFUSAL.format(host=args.host), file=sys.stderr)
        return 2
    if importlib.util.find_spec("viser") is None:
        print(NO_VISER, file=sys.stderr)
        return 2
    from schemas.service import logs

    logs.configure("info")
    if args.allow_remote and not is_loopback(args.host):
        logging.getLogger("firedrop.viewer").warning(
            "viewer on %s WITHOUT access control of its own (--allow-remote): anyone who reaches "
            "it can plan with its API key; keep it behind an authenticating proxy",
            args.host,
        )
    from viewer.app import run

    if args.api_key:
        os.environ["FIREDROP_API_KEY"] = args.api_key  # the viewer's client reads it
    quiet = {} if args.replan_quiet_s is None else {"replan_quiet_s": args.replan_quiet_s}
    return run(
        server_url=args.server, host=args.host, port=args.port, banner=not args.no_banner, **quiet
    )
