"""The service's settings: one pydantic-settings class, read from ``FIREDROP_*`` variables.

Every field is an environment variable named ``FIREDROP_`` + the field name in
capitals, e.g. ``FIREDROP_DATA_DIR`` or ``FIREDROP_API_KEYS=key1,key2``.
docs/service.md has the table.
"""

from __future__ import annotations

import ipaddress
import os
from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field, SecretStr, field_validator
from pydantic_settings import BaseSettings, NoDecode, SettingsConfigDict

from planner import MAX_DEM_BYTES, MAX_DEM_PIXELS, MIN_MAX_SHAPES, library_setting_problem
from schemas import MIN_DEADLINE_S

# A worker holds CasADi, IPOPT and every compiled solver: budget this much
# resident memory for each when sizing the pool from the machine.
WORKER_MEMORY_BUDGET_BYTES = 700 * 1024 * 1024


def warm_up_nodes_problem(parts: object) -> list[int]:
    """FIREDROP_WARM_UP_NODES as three counts, else a ValueError saying what to write."""
    from schemas import Nodes

    hint = "write approach,release,recovery, e.g. FIREDROP_WARM_UP_NODES=12,4,12"
    if not isinstance(parts, list) or len(parts) != 3:
        raise ValueError(f"FIREDROP_WARM_UP_NODES needs 3 counts, got {parts!r}: {hint}")
    try:
        counts = [int(part) for part in parts]
        Nodes(approach=counts[0], release=counts[1], recovery=counts[2])
    except ValueError as exc:  # pydantic's ValidationError is one; it names the stage
        raise ValueError(f"FIREDROP_WARM_UP_NODES={parts!r} is no request's nodes: {exc}") from exc
    return counts


def _split_commas(value: object) -> object:
    if isinstance(value, str):
        return [part.strip() for part in value.split(",") if part.strip()]
    return value


class Settings(BaseSettings):
    """Configuration of one service process. Defaults suit the 127.0.0.1 demo."""

    model_config = SettingsConfigDict(env_prefix="FIREDROP_", extra="ignore")

    data_dir: Path = Field(Path("./var"), description="Where the plan store lives")
    api_keys: Annotated[list[SecretStr], NoDecode] = Field(
        default_factory=list, description="Comma-separated keys; required for writes when set"
    )
    allow_unauthenticated: bool = Field(
        False, description="Allow a non-loopback bind without API keys (closed networks only)"
    )
    cors_origins: Annotated[list[str], NoDecode] = Field(
        default_factory=list, description="Comma-separated origins allowed by CORS; empty = off"
    )

    workers: int | None = Field(
        None, ge=1, le=64, description="Solver worker processes; default from CPUs and memory"
    )
    queue_limit: int | None = Field(
        None, ge=0, le=10_000, description="Plans waiting for a worker; default 4 per worker"
    )
    default_deadline_s: float = Field(5.0, ge=MIN_DEADLINE_S, le=600.0)
    max_deadline_s: float = Field(30.0, ge=MIN_DEADLINE_S, le=600.0)
    kill_grace_s: float = Field(
        3.0, ge=0.0, le=60.0, description="Past its deadline, a worker is killed after this"
    )
    max_nodes_total: int = Field(
        300, ge=10, le=600, description="Approach + release + recovery nodes of one request"
    )
    max_body_bytes: int = Field(256 * 1024, ge=1024, le=64 * 1024 * 1024)
    max_terrain_bytes: int = Field(
        32 * 2**20,
        ge=64 * 1024,
        le=MAX_DEM_BYTES,
        description="Largest DEM (GeoTIFF) body POST /v1/terrains takes; a larger one is 413 "
        "before it is read whole (other bodies keep FIREDROP_MAX_BODY_BYTES)",
    )
    max_terrain_pixels: int = Field(
        4_000_000,
        ge=10_000,
        le=MAX_DEM_PIXELS,
        description="Most pixels an uploaded DEM may have: it is read as float64, several "
        "copies of 8 bytes a pixel in the service's memory while it is checked",
    )
    terrain_body_timeout_s: float = Field(
        120.0,
        gt=0.0,
        le=3600.0,
        description="A DEM upload's body must arrive by then (else 408): a field link is slow",
    )
    max_export_samples: int = Field(
        50_000, ge=100, le=1_000_000, description="Samples one export may have (about 280 B each)"
    )
    max_exports: int = Field(
        2, ge=1, le=64, description="Exports computed at once; one more waits, then 503"
    )
    max_shapes: int | None = Field(
        None,
        ge=MIN_MAX_SHAPES,
        le=1000,
        description="Compiled problems a worker keeps (the workers read FIREDROP_MAX_SHAPES)",
    )
    warm_up_nodes: Annotated[list[int], NoDecode] | None = Field(
        None,
        description="approach,release,recovery nodes each worker builds its problems for at "
        "start (the workers read FIREDROP_WARM_UP_NODES); unset = the default request's",
    )
    header_timeout_s: float = Field(
        10.0, gt=0.0, le=300.0, description="A connection's request headers must arrive by then"
    )
    body_timeout_s: float = Field(
        15.0, gt=0.0, le=600.0, description="A request's body must arrive by then (else 408)"
    )
    max_header_bytes: int = Field(
        16 * 1024,
        ge=1024,
        le=1024 * 1024,
        description="A request's line and headers, in bytes; more is answered 431",
    )
    keep_alive_s: float = Field(5.0, gt=0.0, le=300.0, description="Idle keep-alive closed after")
    max_connections: int = Field(
        256,
        ge=1,
        le=100_000,
        description="Open connections, at most what the descriptor limit allows; more get "
        "the health endpoints only, and 503 for the rest",
    )
    allowed_hosts: Annotated[list[str], NoDecode] = Field(
        default_factory=list,
        description="Host header values served (comma-separated); default: loopback names "
        "when bound to loopback, any otherwise",
    )
    job_retention_s: float = Field(
        3600.0, gt=0.0, description="How long a failed async job's problem stays visible"
    )
    job_lease_s: float = Field(
        30.0,
        ge=0.5,
        le=3600.0,
        description="A replica's claim on a job lasts this long unless renewed; a job whose "
        "replica died is taken over by another this long after",
    )
    store_max_bytes: int | None = Field(
        None, ge=64 * 1024, description="Cap on the SQLite file; full -> 507 (None = disk)"
    )
    log_level: str = "info"
    plan_reuse: bool = Field(
        True,
        description="Answer a plan request identical to an earlier optimal one from the "
        "store instead of solving it again (docs/service.md, Identical requests); a "
        "request's reuse=false asks for a fresh solve either way",
    )
    library: str = Field(
        "on",
        description="Start a cold plan from the library of solved dives (on), sweep the "
        "headings alone (off), or load the library file at this path (the workers read "
        "FIREDROP_LIBRARY)",
    )
    background_compile: bool = Field(
        True,
        description="Compile missing solver libraries in a background process at start-up "
        "(the VM serves meanwhile; the workers swap each library in as it lands)",
    )

    # Beyond one machine (docs/deployment.md): a shared PostgreSQL store and a Ray pool.
    database_url: SecretStr | None = Field(
        None,
        description="postgresql://user:password@host/db: plans and jobs in PostgreSQL "
        "(shared by replicas); unset = the SQLite file under FIREDROP_DATA_DIR",
    )
    pool: Literal["processes", "ray"] = Field(
        "processes", description="Where plans are solved: local worker processes or a Ray cluster"
    )
    ray_address: str | None = Field(
        None, description="Ray cluster to join (host:port or ray://...); unset = a local Ray"
    )

    @field_validator("api_keys", "cors_origins", "allowed_hosts", mode="before")
    @classmethod
    def _comma_separated(cls, value: object) -> object:
        return _split_commas(value)

    @field_validator("warm_up_nodes", mode="before")
    @classmethod
    def _warm_up_nodes(cls, value: object) -> object:
        """Three counts a request's ``nodes`` could have (schemas.Nodes' limits)."""
        value = _split_commas(value)
        if value is None or value == []:
            return None
        return warm_up_nodes_problem(value)

    @field_validator("library")
    @classmethod
    def _library_setting(cls, value: str) -> str:
        problem = library_setting_problem(value)
        if problem is not None:
            raise ValueError(problem)
        return value

    @property
    def database_path(self) -> Path:
        return self.data_dir / "plans.sqlite3"

    @property
    def worker_count(self) -> int:
        return self.workers or default_worker_count()

    @property
    def queue_capacity(self) -> int:
        return self.queue_limit if self.queue_limit is not None else 4 * self.worker_count

    def key_values(self) -> list[str]:
        return [key.get_secret_value() for key in self.api_keys]


def default_worker_count() -> int:
    """One worker per usable CPU, as many as memory allows, at least one."""
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    try:
        available = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        by_memory = max(1, available // WORKER_MEMORY_BUDGET_BYTES)
    except (ValueError, OSError):
        by_memory = cpus or 1
    return max(1, min(cpus or 1, by_memory, 16))


def is_loopback(host: str) -> bool:
    """True for 127.0.0.0/8, ::1 and ``localhost``; any other name counts as public."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False
