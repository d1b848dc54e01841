"""The limit of a stuck-payload-survivable plan: the largest payload for which one exists.

When no plan with the stuck-payload branch is found, the crew needs to know
what would make one possible. The payload is what they can change at once
(fill the bucket less), so the planner bisects it between a light load and the
requested one, with the same heading search, within a bounded number of plans
and seconds; the reason then reports the largest payload that planned.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

from planner.model.scenario import Scenario

LIMIT_PLANS = 6
"""At most this many plans in the bisection (the last at the lightest load, if need be)."""
LIMIT_BUDGET_S = 30.0
"""And at most this many seconds for all of them."""
LIGHTEST_SHARE = 0.1
"""The bisection's light end: this share of the requested payload."""


@dataclass(frozen=True)
class PayloadLimit:
    """The bisection's answer: the largest payload that planned (None: not even the light
    end) and the lightest that did not, with the plans it took."""

    largest_kg: float | None
    failed_kg: float
    plans: int
    out_of_time: bool = False
    """The budget ran out: the last plan may have failed for want of time, not of a plan."""

    def words(self) -> str:
        """The limit in the crew's terms, for the plan's reason."""
        if self.largest_kg is None and self.out_of_time:
            return (
                f"no plan at {self.failed_kg:.3g} kg of payload was found before the deadline: "
                "give a longer deadline_s for the largest payload that has one"
            )
        if self.largest_kg is None:
            return (
                f"not even {self.failed_kg:.3g} kg of payload gives one (bisection stopped "
                f"after {self.plans} plans): start higher, further out or downwind"
            )
        # Rounded down, so that the payload as printed plans too.
        largest = math.floor(self.largest_kg * 1000.0) / 1000.0
        return (
            f"the largest payload for which one exists is {largest:.3f} kg "
            f"(bisection over {self.plans} plans: {self.failed_kg:.3f} kg has none); "
            "carry at most that, or start higher"
        )


def largest_payload(
    scenario: Scenario,
    survives: Callable[[Scenario, float], bool],
    budget_s: float = LIMIT_BUDGET_S,
) -> PayloadLimit:
    """Bisect the payload mass for the largest one whose failsafe plan ``survives``
    (``survives(scenario, deadline)``: a plan was found), between the light end and
    the requested mass; the light end is tried last, only when nothing between planned.

    Why not from the light end: a light payload gives the nominal pull-out little mass
    to lose, so its plan can be the hardest solve of all (0.095 kg into 8 m/s of headwind:
    231 IPOPT iterations on the VM, none found in 1446 compiled, where 0.3-0.5 kg take 90).
    """
    deadline = time.perf_counter() + budget_s
    light = LIGHTEST_SHARE * scenario.payload.mass_kg
    largest: float | None = None
    failed, plans = scenario.payload.mass_kg, 0

    def plans_at(mass: float) -> bool:
        nonlocal plans
        plans += 1
        lighter = replace(scenario, payload=replace(scenario.payload, mass_kg=mass))
        return survives(lighter, deadline)

    while plans < LIMIT_PLANS - 1 and time.perf_counter() < deadline:
        middle = 0.5 * ((largest or light) + failed)
        if plans_at(middle):
            largest = middle
        else:
            failed = middle
    if largest is None:
        if time.perf_counter() >= deadline or not plans_at(light):
            return PayloadLimit(None, light, max(plans, 1), time.perf_counter() >= deadline)
        largest = light
    return PayloadLimit(largest, failed, plans)
