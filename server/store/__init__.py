"""The plan store: every plan with its request and timings, behind a small interface.

``PlanStore`` is what the service needs, plans and accepted jobs; ``TerrainStore`` the
uploaded DEMs, which both stores keep beside the plans (``server.store.terrains``);
``FlightStore`` the flights' reports, kept with their plan (``server.store.flights``);
``SqlitePlanStore`` is the default implementation (one WAL-mode file under
the data directory), ``server.store.postgres.store.PostgresPlanStore`` the one that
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
from server.store.flights import FlightRecord, FlightStore
from server.store.sorties import SortieRecord, SortieStore
from server.store.sqlite.store import SqlitePlanStore
from server.store.terrains import TerrainRecord, TerrainStore

__all__ = [
    "FlightRecord",
    "FlightStore",
    "JobRecord",
    "PlanRecord",
    "PlanStore",
    "SortieRecord",
    "SortieStore",
    "SqlitePlanStore",
    "StoreError",
    "StoreFull",
    "StoreHealth",
    "StoreReadOnly",
    "StoreUnavailable",
    "TerrainRecord",
    "TerrainStore",
]
