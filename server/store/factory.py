"""Which plan store a service opens, from its settings."""

from __future__ import annotations

from server.core.config import Settings
from server.store.base import PlanStore
from server.store.sqlite import SqlitePlanStore


def open_store(settings: Settings) -> PlanStore:
    """The SQLite file under ``FIREDROP_DATA_DIR``; raises ``StoreError`` when it cannot open."""
    return SqlitePlanStore(settings.database_path, settings.store_max_bytes)


def describe_store(settings: Settings) -> str:
    """Where the plans live, for the start-up log line (no password)."""
    return str(settings.database_path)
