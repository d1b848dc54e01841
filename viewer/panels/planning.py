"""Asking the service for plans: at once for the Plan button, debounced for a change.

One background worker (:class:`viewer.session.replanning.LatestJobWorker`) sends the
controls' request, newest only. When only the wind changed since the plan on
screen, it re-plans from that plan (``POST /v1/plans/{id}/replan``, warm start)
and falls back to a new plan if the re-plan is refused.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal, Protocol

from pydantic import ValidationError

import schemas
from firedrop.client import PlanningError, TrajectoryFormat
from viewer.panels.controls import ControlPanel, request_fields
from viewer.panels.plan import PlanPanel
from viewer.session.fields import paths_named
from viewer.session.history import KeptPlan, PlanHistory
from viewer.session.replanning import LatestJobWorker, change_kind, replan_request
from viewer.text.status import validation_text

log = logging.getLogger(__name__)

REPLAN_QUIET_S = 0.6
"""How long the controls must rest before a background re-plan goes out."""

Trigger = Literal["button", "change"]


class PlanningService(Protocol):
    """What the viewer asks of the service (:class:`firedrop.client.FiredropClient`)."""

    def plan(self, request: schemas.PlanRequest, deadline_s: float = 5.0) -> schemas.Plan: ...

    def replan(
        self, plan_id: str, request: schemas.ReplanRequest, deadline_s: float = 5.0
    ) -> schemas.Plan: ...

    def envelope(self, request: schemas.EnvelopeRequest) -> schemas.EnvelopeResponse: ...

    base_url: str
    """The service's address, for the plan URL a ground station fetches."""

    def trajectory(self, plan_id: str, format: TrajectoryFormat = "json") -> str: ...


@dataclass(frozen=True)
class PlanJob:
    """One request for the planning worker: from the Plan button, or a background re-plan."""

    trigger: Trigger
    request: schemas.PlanRequest
    deadline_s: float


ShowPlan = Callable[[KeptPlan, list[KeptPlan], bool], None]
"""Show a new kept plan, given the plans it evicted and whether to frame it."""
Refused = Callable[[str, list[str]], None]
"""The inputs did not plan: the message, and the request paths it names (maybe none)."""
CURRENT_NOTE = "The plan shown is for the current inputs."


def problem_paths(err: PlanningError) -> list[str]:
    """The request paths a service's refusal names: its fields, then those in its words."""
    paths = [e.loc for e in err.problem.errors]
    return list(dict.fromkeys(paths + paths_named(err.problem.detail or "")))


class Planning:
    """Turns the controls into service calls and their answers into kept plans.

    ``show_plan`` puts a new plan on screen; ``on_refused(message, paths)`` is called
    when the inputs did not plan (the panel's status says why; ``paths`` are the request
    fields the refusal names, for the app to highlight); ``on_current`` when the inputs
    are back to those of the plan on screen, which then needs no plan.
    """

    def __init__(
        self,
        service: PlanningService,
        history: PlanHistory,
        controls: ControlPanel,
        panel: PlanPanel,
        show_plan: ShowPlan,
        on_refused: Refused,
        quiet_s: float = REPLAN_QUIET_S,
        on_current: Callable[[], None] = lambda: None,
    ) -> None:
        self._service = service
        self._history = history
        self._controls = controls
        self._panel = panel
        self._show_plan = show_plan
        self._on_refused = on_refused
        self._on_current = on_current
        self.shown: Callable[[], KeptPlan | None] = lambda: history.latest
        """The plan on screen, which a change is compared against (the app sets it)."""
        self.quiet_s = quiet_s
        self.requests_sent = 0
        """How many plan and replan calls went to the service (for the flood check)."""
        self.worker: LatestJobWorker[PlanJob] = LatestJobWorker(self._run)

    def request(self, trigger: Trigger) -> None:
        """Queue a plan of the current controls: at once for the button, debounced otherwise."""
        try:
            request = self._controls.request()
        except ValidationError as exc:
            fields = request_fields(self._controls.values(), self._controls.carried)
            text = validation_text(exc, fields)
            self._panel.set_status(text, "error")
            self._on_refused(text, [".".join(map(str, e["loc"])) for e in exc.errors()])
            return
        job = PlanJob(trigger, request, self._controls.values().deadline_s)
        self.worker.submit(job, delay_s=0.0 if trigger == "button" else self.quiet_s)

    def close(self) -> None:
        self.worker.close()

    def _run(self, job: PlanJob) -> None:
        """On the worker thread: call the service, then show the plan or its problem.

        A change back to the inputs of the plan on screen needs no plan: the status and
        the plan's look say it is current again (a refusal shown before is gone)."""
        latest = self.shown()
        kind = "full" if latest is None else change_kind(latest.sent, job.request)
        if job.trigger == "change" and kind == "none":
            self._panel.set_status(CURRENT_NOTE, "info")
            self._on_current()
            return
        replan_from = None
        if job.trigger == "change" and kind == "wind" and latest is not None:
            if latest.plan.id is not None and latest.plan.entry is not None:
                replan_from = latest
        self._panel.set_busy(True)
        self._panel.set_status(
            "Re-planning with the new wind (warm start)…" if replan_from else "Planning…", "info"
        )
        started = time.monotonic()
        try:
            plan, note = self._ask(job, replan_from)
        except PlanningError as err:
            self._panel.set_status(str(err), "error")
            self._on_refused(str(err), problem_paths(err))
            return
        finally:
            self._panel.set_busy(False)
        self._keep(job, plan, time.monotonic() - started, note)

    def _ask(self, job: PlanJob, replan_from: KeptPlan | None) -> tuple[schemas.Plan, str]:
        """The service's plan for ``job``, re-planned from ``replan_from`` if given; and a
        note to add to the status when the re-plan failed and a new plan answered."""
        if replan_from is not None and replan_from.plan.id is not None:
            try:
                self.requests_sent += 1
                wind = job.request.environment.wind
                plan = self._service.replan(
                    replan_from.plan.id,
                    # The risk settings of the request on screen: the re-plan is
                    # assessed as the plan it replaces would have been.
                    replan_request(replan_from.plan, wind, job.request.risk),
                    deadline_s=job.deadline_s,
                )
                return plan, ""
            except PlanningError as err:
                # The stored plan may be gone (the store is bounded), or the
                # service may fail to re-plan this one: a new plan still
                # answers. Not when it is unreachable or busy, though: a new
                # plan would meet the same fate.
                if err.status in (0, 429, 503):
                    raise
                log.warning("re-plan of %s failed, planning afresh: %s", replan_from.plan.id, err)
                note = f" (re-plan failed with HTTP {err.status}; planned afresh)"
        else:
            note = ""
        self.requests_sent += 1
        return self._service.plan(job.request, deadline_s=job.deadline_s), note

    def _keep(self, job: PlanJob, plan: schemas.Plan, elapsed_s: float, note: str) -> None:
        """Keep and show an optimal plan; say why when there is none."""
        if plan.status != "optimal" or not plan.trajectory:
            reason = plan.reason or "the service gave no reason"
            text = f"No drop planned ({plan.status}): {reason}"
            self._panel.set_status(text, "warning")
            self._on_refused(text, paths_named(reason))
            return
        kept, evicted = self._history.add(plan, job.request)
        # An explicit Plan may turn the heading anywhere: frame it. A background
        # re-plan leaves the camera where the operator put it.
        self._show_plan(kept, evicted, job.trigger == "button")
        how = "re-planned" if plan.replanned_from else "planned"
        self._panel.set_status(
            f"Plan {plan.id} {how} in {elapsed_s:.2f} s: heading {plan.heading_deg:.1f}°." + note,
            "info",
        )
