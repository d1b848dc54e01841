"""A sortie on the service: submitted, polled with its progress, then its drops' plans
fetched, on a worker thread of its own (the GUI stays live meanwhile).

``POST /v1/sorties`` answers 202 with the job; ``GET /v1/sorties/{id}`` is 202 with
``drops_done`` of ``drops_total`` until the sortie is planned, then 200 with it; each drop
with a plan is then ``GET /v1/plans/{plan_id}`` (the routes run through the plans' start,
release and end points).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any, Protocol

import schemas

POLL_S = 0.5
MAX_PLANS_FETCHED = 60
"""Plans fetched for the routes: a longer sortie draws the first ones' routes only."""


class SortieService(Protocol):
    """What a sortie asks of the service (:class:`firedrop.client.FiredropClient`)."""

    def submit_sortie(
        self, request: schemas.SortieRequest | dict[str, Any], deadline_s: float | None = None
    ) -> schemas.SortieJob: ...

    def poll_sortie(self, sortie_id: str) -> schemas.Sortie | schemas.SortieJob: ...

    def get_plan(self, plan_id: str, wait_s: float = 0.0) -> schemas.Plan: ...


Progress = Callable[[schemas.SortieJob], None]
Done = Callable[[schemas.Sortie, dict[str, schemas.Plan]], None]
Failed = Callable[[str], None]


class SortieRun:
    """One sortie at a time: :meth:`start` plans it in the background and calls back with
    its progress, then the sortie and its plans, or the service's message."""

    def __init__(
        self,
        service: SortieService,
        on_progress: Progress,
        on_done: Done,
        on_failed: Failed,
        timeout_s: float = 900.0,
    ) -> None:
        self._service = service
        self._on_progress = on_progress
        self._on_done = on_done
        self._on_failed = on_failed
        self._timeout_s = timeout_s
        self._thread: threading.Thread | None = None
        self._closed = threading.Event()

    @property
    def busy(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def start(self, request: schemas.SortieRequest, deadline_s: float | None = None) -> bool:
        """Plan ``request``; False (and nothing sent) while another sortie is under way."""
        if self.busy:
            return False
        self._thread = threading.Thread(
            target=self._run, args=(request, deadline_s), name="firedrop-sortie", daemon=True
        )
        self._thread.start()
        return True

    def _run(self, request: schemas.SortieRequest, deadline_s: float | None) -> None:
        try:
            sortie = self._planned(request, deadline_s)
            if sortie is None:
                return
            plans = fetch_plans(self._service, sortie)
        except Exception as exc:  # the client's PlanningError, worded for the operator
            self._on_failed(str(exc))
            return
        self._on_done(sortie, plans)

    def _planned(
        self, request: schemas.SortieRequest, deadline_s: float | None
    ) -> schemas.Sortie | None:
        job = self._service.submit_sortie(request, deadline_s)
        self._on_progress(job)
        give_up = time.monotonic() + self._timeout_s
        while not self._closed.wait(POLL_S):
            answer = self._service.poll_sortie(job.id)
            if isinstance(answer, schemas.Sortie):
                return answer
            self._on_progress(answer)
            if time.monotonic() > give_up:
                self._on_failed(
                    f"sortie {job.id} was not planned in {self._timeout_s:.0f} s "
                    f"({answer.drops_done} of {answer.drops_total} drops); it is still on the "
                    "service"
                )
                return None
        return None

    def close(self) -> None:
        self._closed.set()


def fetch_plans(service: SortieService, sortie: schemas.Sortie) -> dict[str, schemas.Plan]:
    """The plans of the sortie's drops that have one, by id (the first
    :data:`MAX_PLANS_FETCHED`)."""
    ids = [d.plan_id for d in sortie.drops if d.plan_id and d.status == "optimal"]
    return {plan_id: service.get_plan(plan_id) for plan_id in ids[:MAX_PLANS_FETCHED]}
