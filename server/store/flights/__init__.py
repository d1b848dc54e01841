"""Stored flights in both stores: the executor's post-flight reports, kept with their plan."""

from server.store.flights.rows import (
    POSTGRES_FLIGHTS,
    SQLITE_FLIGHTS,
    FlightRecord,
    FlightRows,
    FlightStore,
    flight_deletes,
)

__all__ = [
    "POSTGRES_FLIGHTS",
    "SQLITE_FLIGHTS",
    "FlightRecord",
    "FlightRows",
    "FlightStore",
    "flight_deletes",
]
