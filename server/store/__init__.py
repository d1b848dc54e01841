"""The plan store: every plan with its request and timings, behind a small interface.

``PlanStore`` is what the service needs, plans and accepted jobs;
``SqlitePlanStore`` is the default implementation (one WAL-mode file under
the data directory), ``server.store.postgres.PostgresPlanStore`` the one that
replicas share (``FIREDROP_DATABASE_URL``; psycopg is an optional extra, so it
is not imported here).
"""

from server.store.base import (
    JobRecord,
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
    "JobRecord",
    "PlanRecord",
    "PlanStore",
    "SqlitePlanStore",
    "StoreError",
    "StoreFull",
    "StoreHealth",
    "StoreReadOnly",
    "StoreUnavailable",
]
