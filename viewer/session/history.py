"""The plans the operator keeps: the last few, each shown or hidden, two compared.

A plan is kept with the request the controls sent for it, which is what a
later change is compared against (the service may echo a re-planned request
differently from what the controls would produce).
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import schemas

DEFAULT_CAPACITY = 5


@dataclass
class KeptPlan:
    """One plan on screen."""

    number: int
    plan: schemas.Plan
    sent: schemas.PlanRequest
    visible: bool = True

    @property
    def key(self) -> str:
        """A name unique within the session, safe in a scene-tree path."""
        return f"plan{self.number}"

    @property
    def label(self) -> str:
        """What the operator reads in the plan list and the comparison: the plan's name
        (or its release model) and its wind, e.g. ``#1 pump, 6 m/s from 270 deg``."""
        request = self.plan.request
        wind = request.environment.wind
        # The name as sent: the service's echo of the request may not carry it.
        what = self.sent.name or request.name or request.payload.release.model
        replanned = ", re-planned" if self.plan.replanned_from else ""
        return (
            f"#{self.number} {what}, {wind.speed_mps:.0f} m/s from "
            f"{wind.from_bearing_deg:.0f} deg{replanned}"
        )


class PlanHistory:
    """The last ``capacity`` plans, oldest first."""

    def __init__(self, capacity: int = DEFAULT_CAPACITY) -> None:
        if capacity < 1:
            raise ValueError(f"capacity must be at least 1, got {capacity}")
        self.capacity = capacity
        self._kept: OrderedDict[str, KeptPlan] = OrderedDict()
        self._count = 0

    def add(self, plan: schemas.Plan, sent: schemas.PlanRequest) -> tuple[KeptPlan, list[KeptPlan]]:
        """Keep a new plan; return it and the plans dropped to make room."""
        self._count += 1
        kept = KeptPlan(self._count, plan, sent)
        self._kept[kept.key] = kept
        evicted = []
        while len(self._kept) > self.capacity:
            evicted.append(self._kept.popitem(last=False)[1])
        return kept, evicted

    @property
    def latest(self) -> KeptPlan | None:
        return next(reversed(self._kept.values()), None)

    def __iter__(self):
        return iter(list(self._kept.values()))

    def __len__(self) -> int:
        return len(self._kept)

    def by_label(self, label: str) -> KeptPlan | None:
        return next((k for k in self._kept.values() if k.label == label), None)

    def labels(self) -> list[str]:
        return [k.label for k in self._kept.values()]
