"""The SQLite store on a full disk: deletes go on working, and what they free takes new plans.

A deleted plan's pages stay in the file, on SQLite's free list, and the next plans are
written into them; what a write needs from the disk is room for its WAL frames until
they are checkpointed into the file. So the store

- keeps the WAL short (checkpointed every :data:`AUTOCHECKPOINT_PAGES` pages, its file
  cut back to :data:`WAL_KEEP_BYTES`, and truncated after every write when the disk is
  short), so the plans live in the file, not in a WAL no checkpoint can empty;
- keeps a reserve file of :data:`RESERVE_BYTES` beside it, given up when a delete, or a
  write the free list has room for, finds the disk full, and set aside again once the
  WAL is truncated after it: deletes work as long as the disk stays full, and a plan
  fits where deleted ones were;
- says, when a write is refused, what it needed, what there was, and how many plans
  to delete for it (:func:`full_error`).
"""

from __future__ import annotations

import logging
import math
import os
import sqlite3
from pathlib import Path

from server.store.base import StoreFull

log = logging.getLogger("firedrop.store")

RESERVE_BYTES = 512 * 1024
"""The reserve beside the store: room for the WAL of a delete, or of two default plans."""
PLAN_BYTES = 256 * 1024
"""A default plan's size (about 200-240 kB) until the store has written one."""
SHORT_DISK_BYTES = 2 * PLAN_BYTES
"""Free disk below which every write truncates the WAL after it."""
AUTOCHECKPOINT_PAGES = 64
"""WAL pages after which a commit checkpoints (SQLite's default, 1000 pages, is 4 MB:
on a small disk the plans stayed in a WAL that no checkpoint could move)."""
WAL_KEEP_BYTES = 1024 * 1024
"""The WAL file is cut back to this after a checkpoint resets it."""
WRITE_SLACK_BYTES = 64 * 1024
"""A write's b-tree pages and index entries beyond its own bytes."""


def configure(db: sqlite3.Connection) -> None:
    """A short WAL (see the module)."""
    db.execute(f"PRAGMA wal_autocheckpoint = {AUTOCHECKPOINT_PAGES}")
    db.execute(f"PRAGMA journal_size_limit = {WAL_KEEP_BYTES}")


def disk_free(directory: Path) -> int:
    """Bytes a writer may still take on the store's disk (a large number if unknown)."""
    try:
        disk = os.statvfs(directory)
    except OSError:
        return 1 << 62
    return disk.f_bavail * disk.f_frsize


def freed_bytes(db: sqlite3.Connection) -> int:
    """Bytes of the file's free pages: deleted plans' room, which new plans take first."""
    pages = db.execute("PRAGMA freelist_count").fetchone()[0]
    return int(pages) * int(db.execute("PRAGMA page_size").fetchone()[0])


def checkpoint(db: sqlite3.Connection, truncate: bool) -> None:
    """Move the WAL into the file; ``truncate`` gives its disk space back as well."""
    try:
        db.execute(f"PRAGMA wal_checkpoint({'TRUNCATE' if truncate else 'PASSIVE'})")
    except sqlite3.Error as exc:  # Tried again after the next write; the WAL holds it all.
        log.debug("plan store checkpoint failed: %s", exc)


class Reserve:
    """The reserve file (:data:`RESERVE_BYTES`) beside the store."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def held(self) -> bool:
        return self.path.exists()

    def make(self) -> None:
        """Set the reserve aside, if the disk has room for it (a reserve half made is none)."""
        if self.path.exists() or disk_free(self.path.parent) < RESERVE_BYTES:
            return
        try:
            with open(self.path, "wb") as reserve:
                reserve.write(b"\0" * RESERVE_BYTES)
                reserve.flush()
                os.fsync(reserve.fileno())
        except OSError:
            self.path.unlink(missing_ok=True)

    def release(self) -> bool:
        """Give the reserve's space back to the disk; False if there was none."""
        try:
            self.path.unlink()
        except OSError:
            return False
        # Debug: on a full disk every write gives it up and the next sets it aside again.
        log.debug("plan store: disk full, reserve of %d bytes given up", RESERVE_BYTES)
        return True


def full_error(needed: int, free: int, freed: int, what: str = "plan") -> StoreFull:
    """The 507's words: what the write (of a plan, or a DEM) needed, what there is, and what
    to delete for it."""
    room = free + freed
    if what == "DEM":
        advice = (
            f"DELETE /v1/terrains/{{id}} old DEMs or /v1/plans/{{id}} old plans, about "
            f"{_kb(max(needed - room, 0))} of them (each frees its own size)"
        )
    else:
        plans = max(1, math.ceil((needed - room) / max(needed, 1)))
        advice = (
            f"DELETE /v1/plans/{{id}} about {plans} old plan{'s' if plans > 1 else ''} (each "
            "frees its own size for new ones)"
        )
    return StoreFull(
        f"the plan store is full (its disk, or FIREDROP_STORE_MAX_BYTES): this needs about "
        f"{_kb(needed)} (a {what}) and the store has {_kb(room)} ({_kb(free)} free on its "
        f"disk, {_kb(freed)} left by deleted plans and DEMs); nothing was stored and no "
        f"stored plan was lost. Stored plans and DEMs can still be read and deleted: {advice}, "
        "free space on the data directory's disk or raise FIREDROP_STORE_MAX_BYTES"
    )


def _kb(size: int) -> str:
    return f"{size / 1024:.0f} kB"
