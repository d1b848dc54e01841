"""The enumerated values of a plan, each listed once.

The schema's fields take their ``Literal`` types from here and the planner writes
its values with the same types (``planner.report.result.PlanResult``), so a value the
planner can write is a value the schema takes: a new one is added here, or mypy
refuses the code that writes it.
"""

from typing import Literal, get_args

PlanStatus = Literal["optimal", "infeasible", "solver_failed"]
"""How a plan ended: a plan, no plan (``reason`` says why), or the solver failed."""

StageName = Literal["approach", "release", "recovery", "failsafe"]
"""A plan's stages; ``failsafe`` names the stuck-payload branch's samples."""

ReleaseAim = Literal["first", "centroid"]
"""Which landing point a gradual release aims at the target: the first parcel's or the
mass centroid's."""

ReleaseTrigger = Literal["time", "predicted_impact"]
"""What fires the release in a Monte Carlo flight: the clock or the predicted impact."""

ParameterBound = Literal["cap", "floor"]

ObstacleKind = Literal["obstacle", "power_line", "no_fly"]
"""A GeoJSON obstacle's kind: a prism with a height, a wire with a radius, a keep-out zone."""
"""How a flight-stack parameter bounds a plan: at most it (a cap) or at least it (a floor)."""

AssessedPart = Literal["risk", "risk.closed_loop_replanning"]
"""What a plan's assessment may leave out: its Monte Carlo (``risk``), or the re-planning
closed loop inside it (``risk.closed_loop_replanning``). A conventional drop's are the
same, under ``conventional.``."""

OmittedPart = Literal[
    AssessedPart,
    "conventional",
    "conventional.risk",
    "conventional.risk.closed_loop_replanning",
]
"""``Omission.part``: an :data:`AssessedPart` of the plan, the conventional drop, or an
:data:`AssessedPart` of the conventional drop."""

OMITTED_PARTS: dict[OmittedPart, str] = {
    "risk": "the plan's Monte Carlo: `risk` is null",
    "risk.closed_loop_replanning": "the re-planning closed loop of risk.replan_hz: "
    "`risk.closed_loop_replanning` is null",
    "conventional": "the conventional drop: `conventional` is null",
    "conventional.risk": "the conventional drop's Monte Carlo",
    "conventional.risk.closed_loop_replanning": "the conventional drop's re-planning closed loop",
}
"""Each :data:`OmittedPart` with what its omission leaves null (the schema's description)."""

_CONVENTIONAL: dict[OmittedPart, OmittedPart] = {
    "risk": "conventional.risk",
    "risk.closed_loop_replanning": "conventional.risk.closed_loop_replanning",
}


def conventional_part(part: OmittedPart) -> OmittedPart | None:
    """The conventional drop's omission of ``part`` as its plan lists it; None for a part
    a conventional drop does not have (it plans no conventional drop of its own)."""
    return _CONVENTIONAL.get(part)


def _check() -> None:
    """The lists agree, or nothing that imports the schemas starts."""
    assessed = get_args(AssessedPart)
    if (
        set(OMITTED_PARTS) != set(get_args(OmittedPart))
        or set(_CONVENTIONAL) != set(assessed)
        or any(v != f"conventional.{k}" for k, v in _CONVENTIONAL.items())
        or set(get_args(OmittedPart)) != {*assessed, "conventional", *_CONVENTIONAL.values()}
    ):
        raise TypeError("schemas/core/enums.py: OmittedPart, OMITTED_PARTS, _CONVENTIONAL differ")


_check()
