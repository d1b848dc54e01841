"""Background re-planning: debounced, one request at a time, only the newest kept.

Moving a slider fires dozens of updates a second; the service should see one
request after the operator pauses, never a flood. :class:`LatestJobWorker`
runs jobs on one background thread: a job waits ``delay_s`` of quiet before it
runs, a newer job replaces a waiting one (and restarts the wait), and a job
never overlaps another.

:func:`change_kind` decides how to re-plan: when only the wind changed, the
service can warm-start from the stored plan (``POST /v1/plans/{id}/replan``);
anything else needs a new plan.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from typing import Generic, Literal, TypeVar

import schemas

ChangeKind = Literal["none", "wind", "full"]
Job = TypeVar("Job")

log = logging.getLogger(__name__)


def change_kind(previous: schemas.PlanRequest | None, current: schemas.PlanRequest) -> ChangeKind:
    """How ``current`` differs from the request of the plan on screen."""
    if previous is None:
        return "full"
    if previous == current:
        return "none"
    same_but_wind = previous.model_copy(
        update={
            "environment": previous.environment.model_copy(
                update={"wind": current.environment.wind}
            )
        }
    )
    return "wind" if same_but_wind == current else "full"


def replan_request(
    plan: schemas.Plan, wind: schemas.Wind, risk: schemas.RiskSettings | None = None
) -> schemas.ReplanRequest:
    """Re-plan a stored plan from its own entry state, under a new wind.

    ``risk`` is the Monte Carlo the new plan should carry: the service assesses a
    re-plan only when asked (``ReplanRequest.risk`` defaults to off), so without it
    a wind change would answer with ``risk: null`` and the risk box would go blank.
    """
    if plan.entry is None:
        raise ValueError(f"plan {plan.id} has no entry state to re-plan from")
    state = schemas.VehicleState(
        position_m=plan.entry.position_m,
        velocity_mps=plan.entry.velocity_mps,
        pitch_rad=plan.entry.pitch_rad,
    )
    if risk is None:
        return schemas.ReplanRequest(state=state, wind=wind)
    return schemas.ReplanRequest(state=state, wind=wind, risk=risk)


class LatestJobWorker(Generic[Job]):
    """Run ``handler(job)`` on one background thread, newest job only, after a quiet delay."""

    def __init__(self, handler: Callable[[Job], None], name: str = "firedrop-replanner") -> None:
        self._handler = handler
        self._condition = threading.Condition()
        self._pending: Job | None = None
        self._due = 0.0
        self._busy = False
        self._closed = False
        self._thread = threading.Thread(target=self._loop, name=name, daemon=True)
        self._thread.start()

    def submit(self, job: Job, delay_s: float = 0.0) -> None:
        """Queue ``job`` to run after ``delay_s`` of quiet, replacing any job still waiting."""
        with self._condition:
            self._pending = job
            self._due = time.monotonic() + delay_s
            self._condition.notify_all()

    def cancel(self) -> None:
        """Drop the waiting job, if any (a running one finishes)."""
        with self._condition:
            self._pending = None
            self._condition.notify_all()

    def wait_idle(self, timeout_s: float | None = None) -> bool:
        """Block until nothing waits or runs; False on timeout."""
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        with self._condition:
            while self._pending is not None or self._busy:
                remaining = None if deadline is None else deadline - time.monotonic()
                if remaining is not None and remaining <= 0:
                    return False
                self._condition.wait(remaining)
            return True

    def close(self, timeout_s: float = 5.0) -> None:
        with self._condition:
            self._closed = True
            self._pending = None
            self._condition.notify_all()
        self._thread.join(timeout_s)

    def _loop(self) -> None:
        while True:
            with self._condition:
                while not self._closed:
                    if self._pending is not None:
                        wait = self._due - time.monotonic()
                        if wait <= 0:
                            break
                        self._condition.wait(wait)
                    else:
                        self._condition.wait()
                # The wait above ends with a job due, or closed (which drops the job).
                job = self._pending
                if self._closed or job is None:
                    return
                self._pending, self._busy = None, True
            try:
                self._handler(job)
            except Exception:
                # A failed job must not kill the worker: the next slider move
                # deserves its own attempt. The handler reports to the operator.
                log.exception("background job failed")
            finally:
                with self._condition:
                    self._busy = False
                    self._condition.notify_all()
