"""Which plan store a service opens, from its settings."""

from __future__ import annotations

from server.core.config import Settings
from server.store.base import PlanStore
from server.store.sqlite.store import SqlitePlanStore


def open_store(settings: Settings) -> PlanStore:
    """PostgreSQL when ``FIREDROP_DATABASE_URL`` is set, else the SQLite file under
    ``FIREDROP_DATA_DIR``; raises ``StoreError`` (a sentence) when it cannot open."""
    if settings.database_url is not None:
        # Imported here: psycopg is the optional extra firedrop[postgres].
        try:
            from server.store.postgres.store import PostgresPlanStore
        except ImportError:
            from server.store.base import StoreUnavailable

            raise StoreUnavailable(
                "FIREDROP_DATABASE_URL is set but psycopg is not installed; install "
                "firedrop[postgres] (pip install 'firedrop[postgres]') or unset it"
            ) from None
        return PostgresPlanStore(settings.database_url.get_secret_value())
    return SqlitePlanStore(settings.database_path, settings.store_max_bytes, exclusive=True)


def describe_store(settings: Settings) -> str:
    """Where the plans live, for the start-up log line (no password)."""
    if settings.database_url is not None:
        from server.store.postgres.store import where_of

        return f"PostgreSQL {where_of(settings.database_url.get_secret_value())}"
    return str(settings.database_path)
