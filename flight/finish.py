"""A plan finished for flying: what the flight stacks need, added to the planner's plan.

The planner answers in the paper's terms; a flight stack asks what a plan needs
of it (the PX4 and ArduPilot parameters and their ranges). Every plan the
service stores and every plan the command line writes goes through
:func:`finish`, the one place where that is added.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from flight.stacks.limits import flight_stack_limits


def finish(plan: Mapping[str, Any]) -> dict[str, Any]:
    """The plan (``schemas.Plan`` as JSON) with ``flight_stack_limits`` set."""
    return {**plan, "flight_stack_limits": flight_stack_limits(dict(plan))}
