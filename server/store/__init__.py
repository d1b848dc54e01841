"""The plan store: every plan with its request and timings, behind a small interface.

``PlanStore`` is what the service needs; ``SqlitePlanStore`` is the default
implementation (one WAL-mode file under the data directory). A PostgreSQL
store would implement the same protocol.
"""

from server.store.base import (
    PlanRecord,
    PlanStore,
    StoreError,
    StoreFull,
    StoreHealth,
    StoreReadOnly,
    StoreUnavailable,
)
from server.store.sqlite import SqlitePlanStore

__all__ = [
    "PlanRecord",
    "PlanStore",
    "SqlitePlanStore",
    "StoreError",
    "StoreFull",
    "StoreHealth",
    "StoreReadOnly",
    "StoreUnavailable",
]
