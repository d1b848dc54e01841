"""The canonical key of a plan request: identical requests, one solve, the rest from the store.

A key is the SHA-256 of the request as validated (``schemas.PlanRequest``,
every default filled in, dumped as JSON with sorted keys), without the fields
that do not change the plan (the operator's ``name``), and of the code that
makes plans (:func:`code_version`), so a new firedrop never serves an answer
of the old one. ``deadline_s`` is not in the request at all: it is the query's.

Only a plan that is safe to answer again gets a key (:func:`reuse_key`): an
optimal plan that left nothing out and finished inside its deadline. A plan
that ran into its deadline depends on it (a heading sweep cut short, a Monte
Carlo left out) and a later request with more time should get the better one.
"""

from __future__ import annotations

import functools
import hashlib
import json
from importlib import metadata
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]

CODE_PACKAGES = ("planner", "schemas", "flight", "server/pool")
"""What a plan is made by: the planner (with any data file it ships, such as a library of
solved dives), the contract it is validated against, the worker that runs it and the
limits added after it. ``server/request_key.py`` too."""

_NOT_CODE = frozenset({".pyc", ".pyo", ".so", ".o", ".c"})
"""Byte code and compiled solvers: made from the sources hashed, they change no answer."""

IGNORED_FIELDS = frozenset({"name"})
"""Top-level request fields that do not change the plan: the operator's label for it."""


@functools.cache
def code_version() -> str:
    """The distribution's version and a hash of the code that makes plans.

    The package version alone does not move between commits of a checkout, so
    the files themselves are hashed (about 110, a few milliseconds, once per process).
    """
    digest = hashlib.sha256()
    files = [Path(__file__)]
    for package in CODE_PACKAGES:
        files += sorted(
            path
            for path in (REPO / package).rglob("*")
            if path.is_file() and path.suffix not in _NOT_CODE and "__pycache__" not in path.parts
        )
    for path in files:
        digest.update(path.relative_to(REPO).as_posix().encode())
        digest.update(b"\0")
        digest.update(path.read_bytes())
        digest.update(b"\0")
    try:
        release = metadata.version("firedrop")
    except metadata.PackageNotFoundError:
        release = "unknown"
    return f"{release}+{digest.hexdigest()[:16]}"


def canonical_request(request: dict[str, Any]) -> str:
    """``request`` (a ``PlanRequest.model_dump(mode="json")``) as canonical JSON.

    Sorted keys and no whitespace, so the order fields came in and whether a
    default was spelled out make no difference; ``name`` is left out.
    """
    kept = {k: v for k, v in request.items() if k not in IGNORED_FIELDS}
    return json.dumps(kept, sort_keys=True, separators=(",", ":"), allow_nan=False)


def request_key(request: dict[str, Any]) -> str:
    """The key of a validated request: SHA-256 of the code version and canonical JSON."""
    text = f"{code_version()}\n{canonical_request(request)}"
    return hashlib.sha256(text.encode()).hexdigest()


def reusable(status: str, omitted: list[Any], wall_ms: float, deadline_s: float) -> bool:
    """Whether a plan may answer an identical request again.

    Optimal, nothing omitted, and done before its deadline: the search stops
    starting solves only once the deadline has passed, so a plan that finished
    earlier tried every heading it would have tried with any longer deadline.
    """
    return status == "optimal" and not omitted and wall_ms < deadline_s * 1e3


def reuse_key(
    request: dict[str, Any], status: str, omitted: list[Any], wall_ms: float, deadline_s: float
) -> str | None:
    """The key to store a plan under, or None for a plan never to be answered again."""
    return request_key(request) if reusable(status, omitted, wall_ms, deadline_s) else None
