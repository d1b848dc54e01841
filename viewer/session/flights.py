"""A plan's flights on the service: the latest one fetched (its report and flown track)."""

from __future__ import annotations

from typing import Protocol

import schemas


class FlightService(Protocol):
    """The calls of ``firedrop.client.FiredropClient`` this needs."""

    def list_flights(
        self, plan_id: str, limit: int = 20, cursor: str | None = None
    ) -> schemas.FlightPage: ...

    def get_flight(self, plan_id: str, flight_id: str) -> schemas.Flight: ...


def latest_flight(service: FlightService, plan_id: str) -> tuple[schemas.Flight | None, int]:
    """The plan's newest flight (None when it has none) and how many the first page lists."""
    page = service.list_flights(plan_id, limit=20)
    if not page.items:
        return None, 0
    newest = page.items[0]
    count = len(page.items)
    return service.get_flight(plan_id, newest.id), count
