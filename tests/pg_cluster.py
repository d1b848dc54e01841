"""A throwaway PostgreSQL server for the tests: initdb, pg_ctl start, a database per test.

The tests start and stop it themselves, from Debian's binaries
(``/usr/lib/postgresql/<version>/bin``). ``initdb`` and ``pg_ctl`` refuse to run
as root, so as root they run as the ``postgres`` user. Trust authentication on
loopback only: the server listens on 127.0.0.1 and a private socket directory.
"""

from __future__ import annotations

import itertools
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import psycopg
from service_harness import free_port

BIN_GLOB = "/usr/lib/postgresql/*/bin"


class ClusterMissing(RuntimeError):
    """PostgreSQL's server binaries are not installed."""


def find_bin() -> Path:
    """The newest installed PostgreSQL's bin directory; ``ClusterMissing`` says how to get one."""
    found = sorted(
        Path("/usr/lib/postgresql").glob("*/bin/initdb"),
        key=lambda p: int(p.parent.parent.name) if p.parent.parent.name.isdigit() else 0,
    )
    if not found:
        raise ClusterMissing(
            f"PostgreSQL's initdb is not installed ({BIN_GLOB}/initdb is missing), so the "
            "PostgreSQL store tests cannot start their server. Install Debian's postgresql "
            "(`make postgres` as root, or `apt-get install postgresql`)"
        )
    return found[-1].parent


class PgCluster:
    """One PostgreSQL server in a temporary directory, on a free loopback port."""

    def __init__(self) -> None:
        self.bin = find_bin()
        self.root = Path(tempfile.mkdtemp(prefix="firedrop-pg-"))
        self.data = self.root / "data"
        self.port = free_port()
        self._names = itertools.count(1)
        # Root may not run initdb: the postgres user owns the directory and runs the server.
        self._as = ["runuser", "-u", "postgres", "--"] if os.geteuid() == 0 else []
        if self._as:
            shutil.chown(self.root, "postgres", "postgres")

    def _run(self, tool: str, *args: str) -> None:
        done = subprocess.run(
            [*self._as, str(self.bin / tool), *args], capture_output=True, text=True, timeout=120
        )
        if done.returncode != 0:
            raise RuntimeError(f"{tool} {' '.join(args)} failed:\n{done.stdout}\n{done.stderr}")

    def init(self) -> PgCluster:
        # --no-sync and fsync=off: a test server need not survive a power cut, only be quick.
        self._run(
            "initdb",
            "-D",
            str(self.data),
            "-A",
            "trust",
            "-U",
            "postgres",
            "-E",
            "UTF8",
            "--locale=C",
            "--no-sync",
        )
        return self

    def start(self) -> PgCluster:
        options = (
            f"-p {self.port} -k {self.root} -c listen_addresses=127.0.0.1 -c fsync=off "
            "-c max_connections=200"
        )
        self._run(
            "pg_ctl",
            "-D",
            str(self.data),
            "-o",
            options,
            "-l",
            str(self.root / "server.log"),
            "-w",
            "-t",
            "60",
            "start",
        )
        return self

    def stop(self) -> None:
        self._run("pg_ctl", "-D", str(self.data), "-m", "fast", "-w", "stop")

    def url(self, database: str = "postgres") -> str:
        return f"postgresql://postgres@127.0.0.1:{self.port}/{database}"

    def create_database(self) -> str:
        """A fresh, empty database; its URL."""
        name = f"firedrop_test_{next(self._names)}"
        with psycopg.connect(self.url(), autocommit=True) as db:
            db.execute(f"CREATE DATABASE {name}")
        return self.url(name)

    def destroy(self) -> None:
        """Stop the server if it runs and remove every file it had."""
        try:
            self.stop()
        except RuntimeError:
            pass  # Not running (a test stopped it, or it never started).
        shutil.rmtree(self.root, ignore_errors=True)
