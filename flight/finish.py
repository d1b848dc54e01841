"""A plan finished for flying: what the flight stacks need, and the go/no-go verdict,
added to the planner's plan.

The planner answers in the paper's terms; a flight stack asks what a plan needs
of it (the PX4 and ArduPilot parameters and their ranges), and an operator asks whether
to fly (the verdict, from the plan's figures and its request's thresholds). Every plan
the service stores and every plan the command line writes goes through :func:`finish`,
the one place where both are added.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from flight.stacks.limits import flight_stack_limits
from flight.verdict import verdict


def finish(plan: Mapping[str, Any]) -> dict[str, Any]:
    """The plan (``schemas.Plan`` as JSON) with ``flight_stack_limits`` and ``verdict`` set."""
    finished = {**plan, "flight_stack_limits": flight_stack_limits(dict(plan))}
    finished["verdict"] = verdict(finished)
    return finished
