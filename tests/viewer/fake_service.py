"""A fake planning service for the viewer's tests, and a viser server on a free port.

``FakeService`` has the interface the viewer uses of
firedrop.client.FiredropClient (``viewer.panels.planning.PlanningService``): it records
its calls and answers with made-up plans or a given problem.
"""

from __future__ import annotations

import socket

from made_up_plans import make_plan

import schemas
from firedrop.client import PlanningError


class FakeService:
    """Records plan and replan calls; answers with made-up plans or a given problem."""

    base_url = "http://fake-service:8000"

    def __init__(self) -> None:
        self.calls: list[tuple[str, object]] = []
        self.export_refusal: PlanningError | None = None
        self.refuse_with: PlanningError | None = None
        self.replan_refusal: PlanningError | None = None
        self.infeasible = False

    def _answer(self, request, replanned_from=None):
        if self.refuse_with is not None:
            raise self.refuse_with
        n = len([call for call in self.calls if call[0] in ("plan", "replan")]) - 1
        plan = make_plan(plan_id=f"fake{n}", heading_deg=10.0 * n)
        plan = plan.model_copy(update={"request": request, "replanned_from": replanned_from})
        if self.infeasible:
            plan = plan.model_copy(
                update={
                    "status": "infeasible",
                    "reason": "no path clears the terrain",
                    "trajectory": [],
                    "heading_deg": None,
                }
            )
        return plan

    def plan(self, request, deadline_s=5.0):
        self.calls.append(("plan", request))
        return self._answer(request)

    def envelope(self, request):
        self.calls.append(("envelope", request))
        return make_plan().envelope

    def replan(self, plan_id, request, deadline_s=5.0):
        self.calls.append(("replan", (plan_id, request)))
        if self.replan_refusal is not None:
            raise self.replan_refusal
        return self._answer(schemas.PlanRequest(payload=schemas.Payload(mass_kg=0.85)), plan_id)

    def trajectory(self, plan_id, format="json"):
        self.calls.append(("trajectory", (plan_id, format)))
        if self.export_refusal is not None:
            raise self.export_refusal
        return f"export of {plan_id} as {format}\n"

    def planning_calls(self) -> list[tuple[str, object]]:
        """The plan and replan calls, without the envelope look-ups and the exports."""
        return [(kind, args) for kind, args in self.calls if kind not in ("envelope", "trajectory")]


def problem(status: int, title: str, detail: str) -> PlanningError:
    return PlanningError(status, schemas.Problem(title=title, status=status, detail=detail))


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]
