"""Stored DEMs in both stores: the record, the ``TerrainStore`` protocol, the row and the reads.

A DEM is one row of ``terrains``: its id, when it was stored, its metadata
(``schemas.TerrainInfo`` as JSON, written once at upload) and the GeoTIFF's
bytes as uploaded. Look-ups and listings read the metadata and leave the
bytes, which only :meth:`TerrainReads.terrain_file` reads (the file is last in
the row, so SQLite does not touch its pages for the others). The reads are
written once on :mod:`server.store.rows`' dialects; the two writes (insert,
delete) are each store's, in its transaction and with its errors.
"""

from __future__ import annotations

import builtins
from dataclasses import dataclass
from datetime import datetime
from typing import Any, ClassVar, Protocol

from server.store.base import StoreHealth
from server.store.rows import Dialect, older_than

TERRAIN_FIELDS = ("id", "created_at", "metadata_json")
"""A DEM's row without its file, in the order ``terrain_record`` reads it."""


@dataclass(frozen=True)
class TerrainRecord:
    """One stored DEM: its metadata, and its GeoTIFF when it was read with it."""

    id: str
    created_at: datetime
    metadata_json: str
    """``schemas.TerrainInfo`` as JSON."""
    tiff: bytes | None = None
    """The file as uploaded; None in what the look-ups and listings read."""


class TerrainStore(Protocol):
    """What the service needs of a store to keep DEMs (both stores implement it)."""

    def put_terrain(self, record: TerrainRecord) -> None:
        """Store a DEM with its file, committed before it returns, or raise ``StoreError``."""
        ...

    def get_terrain(self, terrain_id: str) -> TerrainRecord | None:
        """The DEM's metadata (no file), or None."""
        ...

    def terrain_file(self, terrain_id: str) -> bytes | None:
        """The DEM's GeoTIFF as uploaded, or None."""
        ...

    def list_terrains(
        self, *, limit: int, before: tuple[datetime, str] | None = None
    ) -> builtins.list[TerrainRecord]:
        """Newest first; ``before`` is the (created_at, id) of the last item of the page before."""
        ...

    def delete_terrain(self, terrain_id: str) -> bool: ...

    def count_terrains(self) -> int: ...

    def health(self) -> StoreHealth:
        """The store's state, as ``PlanStore.health``: the DEMs live in the same database."""
        ...


def terrain_insert(dialect: Dialect, record: TerrainRecord) -> tuple[str, tuple[Any, ...]]:
    """The INSERT of one DEM with its file, and its values."""
    if record.tiff is None:
        raise ValueError("a DEM is stored with its file")
    sql = (
        f"INSERT INTO terrains ({dialect.columns(TERRAIN_FIELDS)}, tiff) "
        f"VALUES ({dialect.marks(len(TERRAIN_FIELDS) + 1)})"
    )
    values = (record.id, dialect.to_db(record.created_at), record.metadata_json, record.tiff)
    return sql, values


def terrain_record(dialect: Dialect, row: tuple[Any, ...]) -> TerrainRecord:
    terrain_id, created, metadata_json = row
    return TerrainRecord(terrain_id, dialect.from_db(created), metadata_json)


class TerrainReads:
    """The reads of DEMs; mixed into ``SqlitePlanStore`` and ``PostgresPlanStore``."""

    _dialect: ClassVar[Dialect]

    def _read(self, sql: str, args: tuple[Any, ...]) -> builtins.list[tuple[Any, ...]]:
        raise NotImplementedError  # The store's: its connection, its errors as StoreError.

    def _has_terrains(self) -> bool:
        """Whether the store has its ``terrains`` table (a read-only store from before may not)."""
        return True

    def get_terrain(self, terrain_id: str) -> TerrainRecord | None:
        if not self._has_terrains():
            return None
        dialect = self._dialect
        rows = self._read(
            f"SELECT {dialect.columns(TERRAIN_FIELDS)} FROM terrains WHERE id = {dialect.mark}",
            (terrain_id,),
        )
        return terrain_record(dialect, rows[0]) if rows else None

    def terrain_file(self, terrain_id: str) -> bytes | None:
        if not self._has_terrains():
            return None
        sql = f"SELECT tiff FROM terrains WHERE id = {self._dialect.mark}"
        rows = self._read(sql, (terrain_id,))
        return bytes(rows[0][0]) if rows else None

    def list_terrains(
        self, *, limit: int, before: tuple[datetime, str] | None = None
    ) -> builtins.list[TerrainRecord]:
        if not self._has_terrains():
            return []
        dialect = self._dialect
        sql = f"SELECT {dialect.columns(TERRAIN_FIELDS)} FROM terrains"
        args: list[Any] = []
        if before is not None:
            clause, args = older_than(dialect, before)
            sql += f" WHERE {clause}"
        sql += f" ORDER BY {dialect.created} DESC, id DESC LIMIT {dialect.mark}"
        return [terrain_record(dialect, row) for row in self._read(sql, (*args, limit))]

    def count_terrains(self) -> int:
        if not self._has_terrains():
            return 0
        return int(self._read("SELECT count(*) FROM terrains", ())[0][0])
