"""Schemathesis at volume against a real service: every check and operation, every answer counted.

The long run of issue 23 (the suite's ``tests/server/api/test_service_schemathesis.py``
is the short one): starts a real ``firedrop serve`` (one worker by default, a short
``FIREDROP_MAX_DEADLINE_S`` so each generated ``deadline_s`` is short), then sends
schema-generated cases, valid and invalid, operation by operation and round by round
(a new hypothesis seed each round) until ``--requests`` were sent. Every answer is
checked with every schemathesis check (``--checks all``), the planner's physics
refusals excepted as in the suite. Prints the counts by status code and the failures
with a curl command each; exits 1 on any 5xx or failed check.

    .venv/bin/python -m bench.service.fuzz_service [--requests 5000] [--workers 1]
        [--max-deadline-s 2] [--risk-off] [--seed 23]
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import functools
import os
import re
import signal
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import httpx

from schemas import cross_field_rule  # what the schema cannot state field by field

REPO = Path(__file__).resolve().parents[2]
KEY = "fuzz-key"
PHYSICS = "urn:firedrop:problem:scenario-rejected"

SOLVING = {"POST /v1/plans", "POST /v1/plans/{plan_id}/replan"}
SOLVING_SHARE = 0.5
"""The solving operations get this share of another operation's cases: each valid one
runs the planner for up to its deadline."""


@dataclass
class Tally:
    """What the run sent and what came back."""

    requests: int = 0
    by_status: collections.Counter = field(default_factory=collections.Counter)
    by_operation: collections.Counter = field(default_factory=collections.Counter)
    failures: list[str] = field(default_factory=list)
    failed_checks: collections.Counter = field(default_factory=collections.Counter)
    jobs: collections.Counter = field(default_factory=collections.Counter)
    """The final status of each plan answered 202: a 504 or 500 may wait behind one."""

    def note(self, what: str, case) -> None:
        """Keep a failure, with the curl command that repeats it (the first 40)."""
        if len(self.failures) < 40:
            self.failures.append(f"{what}\n    {case.as_curl_command()}")


def job_outcome(url: str, location: str, give_up_s: float = 180.0) -> int:
    """The status a queued plan ends with (polled at ``Location``); 0 if it never ends."""
    stop = time.monotonic() + give_up_s
    while location and time.monotonic() < stop:
        answer = httpx.get(url + location, timeout=30)
        if answer.status_code != 202:
            return answer.status_code
        time.sleep(float(answer.headers.get("retry-after", 1)))
    return 0


def _physics_refusal(response) -> bool:
    """A 422 of the planner's physics or of a rule of :data:`CROSS_FIELD_RULES`."""
    if response.status_code != 422:
        return False
    try:
        problem = response.json()
    except ValueError:
        return False
    locs = {error.get("loc") for error in problem.get("errors", [])}
    ruled = bool(locs) and all(cross_field_rule(str(loc)) for loc in locs)
    return problem.get("type") == PHYSICS or ruled


@functools.cache
def _checks_by_mode() -> dict[str, list]:
    """Every schemathesis check, per generation mode, with the physics refusals allowed."""
    from schemathesis.checks import CHECKS, load_all_checks
    from schemathesis.specs.openapi.checks import positive_data_acceptance

    load_all_checks()
    modes = {"positive_data_acceptance": "positive", "negative_data_rejection": "negative"}

    def acceptance_but_physics(ctx, response, case):
        if _physics_refusal(response):
            return None
        return positive_data_acceptance(ctx, response, case)

    every = list(CHECKS.get_all())
    return {
        mode: [
            acceptance_but_physics if c is positive_data_acceptance else c
            for c in every
            if modes.get(c.__name__, mode) == mode
        ]
        for mode in ("positive", "negative")
    }


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def start_service(args, data_dir: Path, log_path: Path) -> tuple[subprocess.Popen, str]:
    """A real ``firedrop serve`` on a free port, ready (its workers' solvers built)."""
    port = _free_port()
    env = {
        **os.environ,
        "FIREDROP_DATA_DIR": str(data_dir),
        "FIREDROP_API_KEYS": KEY,
        "FIREDROP_WORKERS": str(args.workers),
        "FIREDROP_MAX_DEADLINE_S": str(args.max_deadline_s),
        "FIREDROP_DEFAULT_DEADLINE_S": str(args.max_deadline_s),
        "FIREDROP_MAX_NODES_TOTAL": str(args.max_nodes),
        "FIREDROP_LOG_LEVEL": "info",  # one access line per request, its status counted
        # Compiling 16 libraries took 3 min each on the shared 2 cores: off unless asked.
        "FIREDROP_BACKGROUND_COMPILE": "true" if args.compile else "false",
    }
    log = open(log_path, "wb")  # noqa: SIM115 - the service writes to it until it stops
    process = subprocess.Popen(
        [sys.executable, "-m", "firedrop", "serve", "--port", str(port)],
        cwd=REPO,
        env=env,
        stdout=log,
        stderr=log,
        start_new_session=True,
    )
    url = f"http://127.0.0.1:{port}"
    give_up = time.monotonic() + 600
    try:
        while time.monotonic() < give_up:
            if process.poll() is not None:
                raise SystemExit(f"the service exited; its log is {log_path}")
            with contextlib.suppress(httpx.HTTPError):
                if httpx.get(url + "/readyz", timeout=2).status_code == 200:
                    return process, url
            time.sleep(0.5)
        raise SystemExit("the service did not become ready within 600 s")
    except BaseException:  # Ctrl-C or SIGTERM too: the service does not outlive the run
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGTERM)
        raise


COMPILE_SETTLED = (
    "background compile done",
    "every library for nodes",
    "background compile failed",
)
"""The service's log lines that end its background compile (server/background_compile.py)."""


def wait_for_compile(log_path: Path, give_up_s: float = 1200.0) -> float:
    """Wait until the service's background compile has settled; the seconds waited. The
    compiler shares the cores with the workers: fuzzing meanwhile measures the compiler."""
    started = time.monotonic()
    while time.monotonic() - started < give_up_s:
        text = log_path.read_text(errors="replace")
        if any(line in text for line in COMPILE_SETTLED):
            break
        time.sleep(2.0)
    return time.monotonic() - started


def _risk_off(case) -> None:
    """``risk.samples`` 0 in a generated plan body that asks for a valid risk section."""
    body = getattr(case, "body", None)
    if isinstance(body, dict) and isinstance(body.get("risk"), dict):
        body["risk"] = {**body["risk"], "samples": 0, "sample_flights": 0}


def fuzz_operation(operation, mode, url: str, examples: int, seed: int, tally: Tally, args):
    """Send up to ``examples`` generated cases of one operation in one mode, check each."""
    from hypothesis import HealthCheck, Phase, given, settings
    from hypothesis import seed as hypothesis_seed
    from schemathesis.core.failures import FailureGroup

    label = f"{operation.method.upper()} {operation.path}"
    checks = _checks_by_mode()[mode.value]
    headers = {"X-API-Key": KEY}

    @hypothesis_seed(seed)
    @settings(
        max_examples=examples,
        deadline=None,
        database=None,
        phases=[Phase.explicit, Phase.generate],
        suppress_health_check=list(HealthCheck),
    )
    @given(case=operation.as_strategy(generation_mode=mode))
    def run(case) -> None:
        if args.risk_off and mode.value == "positive":
            _risk_off(case)
        response = case.call(base_url=url, headers=headers, timeout=120)
        tally.requests += 1
        tally.by_status[response.status_code] += 1
        tally.by_operation[label] += 1
        # A failed check is recorded, not raised: hypothesis would stop and shrink.
        try:
            case.validate_response(response, checks=checks, headers=headers)
        except (FailureGroup, Exception) as exc:  # FailureGroup is a BaseExceptionGroup
            names = sorted({type(f).__name__ for f in getattr(exc, "exceptions", [exc])})
            tally.failed_checks.update(names)
            summary = " | ".join(str(exc).strip().splitlines()[:6])
            tally.note(f"{label} ({mode.value}) {response.status_code}: {summary}", case)
        if response.status_code == 202 and label in SOLVING:
            location = response.headers.get("location") or [""]  # schemathesis: lists
            final = job_outcome(url, location[0] if isinstance(location, list) else location)
            tally.jobs[final] += 1
            if final >= 500:
                tally.note(f"{label} ({mode.value}) 202, then the job {final}", case)

    run()


def fuzz(url: str, args, tally: Tally) -> int:
    """Rounds over every operation and both modes until ``args.requests`` were sent."""
    import schemathesis
    from hypothesis.errors import Unsatisfiable
    from schemathesis.core.result import Ok

    # A DEM upload's body is a GeoTIFF's bytes (POST /v1/terrains): sent as raw bytes, as the
    # suite's schemathesis test sends it. Without it the first upload case stops the run.
    schemathesis.serializer.alias("image/tiff", "application/octet-stream")
    document = httpx.get(url + "/openapi.json", timeout=30).json()
    schema = schemathesis.openapi.from_dict(document)
    schema.config.update(base_url=url)
    operations = []
    for result in schema.get_all_operations():
        if not isinstance(result, Ok):  # an error of the document itself: stop on it
            raise SystemExit(f"the OpenAPI document has an invalid operation: {result.err()}")
        operations.append(result.ok())
    modes = [schemathesis.GenerationMode.POSITIVE, schemathesis.GenerationMode.NEGATIVE]
    rounds = 0
    while tally.requests < args.requests:
        left = args.requests - tally.requests
        per_operation = max(10, left // (2 * len(operations)) + 1)
        for operation in operations:
            label = f"{operation.method.upper()} {operation.path}"
            share = SOLVING_SHARE if label in SOLVING else 1.0
            for mode in modes:
                with contextlib.suppress(Unsatisfiable):  # no invalid input exists for it
                    examples = max(5, int(per_operation * share))
                    fuzz_operation(operation, mode, url, examples, args.seed + rounds, tally, args)
        rounds += 1
        print(
            f"round {rounds}: {tally.requests} requests, {dict(sorted(tally.by_status.items()))}",
            file=sys.stderr,
            flush=True,
        )
    return rounds


def logged_statuses(log_path: Path) -> collections.Counter:
    """The statuses of the service's own access lines (requests the checks sent too)."""
    counts: collections.Counter = collections.Counter()
    # The field, not a listing's ``?status=`` filter inside the logged path (a fuzzed
    # ``status=698`` was counted as a 698 answer).
    pattern = re.compile(r"logger=firedrop\.access .*? status=(\d{3})\b")
    for line in log_path.read_text(errors="replace").splitlines():
        match = pattern.search(line)
        if match:
            counts[int(match.group(1))] += 1
    return counts


def report(tally: Tally, logged: collections.Counter, rounds: int, seconds: float, args) -> int:
    """Print the counts and failures; 1 when anything answered 5xx or failed a check."""
    fives = sum(n for code, n in tally.by_status.items() if code >= 500)
    logged_fives = {code: n for code, n in sorted(logged.items()) if code >= 500}
    print(
        f"firedrop fuzz: {tally.requests} requests in "
        f"{f'{rounds} rounds' if rounds >= 0 else 'a run stopped early'}, {seconds / 60:.1f} min; "
        f"{args.workers} worker(s), deadline_s <= {args.max_deadline_s:g}, nodes <= "
        f"{args.max_nodes}, risk {'off' if args.risk_off else 'as generated'}, seed {args.seed}"
    )
    print("sent, by status: " + ", ".join(f"{c} x {n}" for c, n in sorted(tally.by_status.items())))
    print(
        "service's access log, by status: "
        + ", ".join(f"{c} x {n}" for c, n in sorted(logged.items()))
    )
    print("by operation: " + ", ".join(f"{op} {n}" for op, n in sorted(tally.by_operation.items())))
    print(
        "plans answered 202, as they ended: "
        + (", ".join(f"{c} x {n}" for c, n in sorted(tally.jobs.items())) or "none")
    )
    job_fives = sum(n for code, n in tally.jobs.items() if code >= 500 or code == 0)
    print(f"5xx: {fives} answered, {job_fives} jobs, logged {logged_fives or 'none'}")
    print(
        "failed checks: "
        + (", ".join(f"{k} x {n}" for k, n in tally.failed_checks.items()) or "none")
    )
    for failure in tally.failures:
        print("  " + failure)
    return 1 if fives or job_fives or logged_fives or tally.failed_checks else 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--requests", type=int, default=5000, help="at least this many")
    parser.add_argument("--workers", type=int, default=1, help="FIREDROP_WORKERS")
    parser.add_argument(
        "--max-deadline-s",
        type=float,
        default=2.0,
        help="FIREDROP_MAX_DEADLINE_S: the largest deadline_s generated",
    )
    parser.add_argument("--max-nodes", type=int, default=120, help="FIREDROP_MAX_NODES_TOTAL")
    parser.add_argument(
        "--risk-off",
        action="store_true",
        help="risk.samples 0 in the valid plan bodies (a lighter run)",
    )
    parser.add_argument(
        "--compile",
        action="store_true",
        help="let the service compile its missing solver libraries first, and wait for it",
    )
    parser.add_argument("--seed", type=int, default=23)
    parser.add_argument("--log", type=Path, help="keep the service's log here")
    args = parser.parse_args(argv)
    # SIGTERM (timeout(1), a CI runner) unwinds like Ctrl-C, so the service is stopped.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))

    with tempfile.TemporaryDirectory(prefix="firedrop-fuzz-") as tmp:
        log_path = args.log or Path(tmp) / "service.log"
        process, url = start_service(args, Path(tmp) / "data", log_path)
        try:
            if args.compile:
                waited = wait_for_compile(log_path)
                print(f"background compile settled in {waited:.0f} s", file=sys.stderr, flush=True)
            tally, started = Tally(), time.perf_counter()
            rounds = -1  # stopped before its first round ended
            with contextlib.suppress(KeyboardInterrupt, SystemExit):  # report what was sent
                rounds = fuzz(url, args, tally)
        finally:
            os.killpg(process.pid, signal.SIGTERM)
            process.wait(60)
        return report(tally, logged_statuses(log_path), rounds, time.perf_counter() - started, args)


if __name__ == "__main__":
    raise SystemExit(main())
