"""The plans the operator keeps: the last few, each shown or hidden, two compared.

A plan is kept with the request the controls sent for it, which is what a
later change is compared against (the service may echo a re-planned request
differently from what the controls would produce).
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import schemas
from viewer.session.fields import change_words, first_words

DEFAULT_CAPACITY = 5


@dataclass
class KeptPlan:
    """One plan on screen."""

    number: int
    plan: schemas.Plan
    sent: schemas.PlanRequest
    changes: str = ""
    """What differs from the plan kept before it (or the first plan's main inputs)."""

    @property
    def key(self) -> str:
        """A name unique within the session, safe in a scene-tree path."""
        return f"plan{self.number}"

    @property
    def label(self) -> str:
        """What the operator reads in the plan list, the scene and the comparison: the
        plan's name, then what differs from the plan before it, e.g. ``#3 slope 20 %,
        failsafe on``; two plans' labels differ where their inputs do."""
        # The name as sent: the service's echo of the request may not carry it.
        name = self.sent.name or self.plan.request.name
        replanned = " (re-planned)" if self.plan.replanned_from else ""
        named = f"{name}: " if name else ""
        return f"#{self.number} {named}{self.changes}{replanned}"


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
        before = self.latest
        changes = first_words(sent) if before is None else change_words(before.sent, sent)
        kept = KeptPlan(self._count, plan, sent, changes)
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
