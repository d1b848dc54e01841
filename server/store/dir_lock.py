"""One service process per SQLite data directory, held by a lock file beside the store.

Two processes on one SQLite file would each take the other's jobs for abandoned ones
(SQLite hands a job to whoever claims it, at once) and solve them twice. So the
service holds an exclusive ``flock`` on ``plans.sqlite3.lock`` for as long as it runs
(the kernel lets go when the process dies, kill -9 included), and a second one on the
same directory refuses to start, naming the first one's pid. Replicas share a
PostgreSQL database instead (docs/deployment.md).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
from pathlib import Path

from server.store.base import StoreUnavailable


class StoreInUse(StoreUnavailable):
    """Another process holds this SQLite store."""


class DataDirLock:
    """The exclusive lock on ``path`` (``plans.sqlite3.lock``), taken at once or refused."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._fd: int | None = self._open()
        if self._fd is None:
            return  # A read-only directory without a lock file: nobody can write here.
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = self._holder()
            os.close(self._fd)
            self._fd = None
            raise StoreInUse(
                f"another firedrop service{holder} uses the data directory {path.parent} "
                "(FIREDROP_DATA_DIR): one process per SQLite store, or each would take the "
                "other's jobs. Stop it, give this one another FIREDROP_DATA_DIR, or let "
                "replicas share a PostgreSQL database (FIREDROP_DATABASE_URL)"
            ) from None
        with contextlib.suppress(OSError):  # A full disk has no room for the pid: fine.
            os.ftruncate(self._fd, 0)
            os.write(self._fd, f"{os.getpid()}\n".encode())

    def _open(self) -> int | None:
        try:
            return os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            if exc.errno not in (errno.EROFS, errno.EACCES, errno.EPERM):
                raise
        try:
            return os.open(self.path, os.O_RDONLY)
        except FileNotFoundError:
            return None

    def _holder(self) -> str:
        try:
            pid = self.path.read_text().strip()
        except OSError:
            return ""
        return f" (pid {pid})" if pid.isdigit() else ""

    def release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None
