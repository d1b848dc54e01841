"""What a crew decides on: the go / no-go verdict and the abort gate of a plan."""

from pydantic import Field

from schemas.core.base import Output, Vec3

VerdictFigure = bool | float | str | None
"""A figure of a verdict's reason, as the plan states it: a number, a flag or a word."""


class VerdictReason(Output):
    """One reason of a verdict: which figure, its value, the threshold it met or broke."""

    passed: bool = Field(True, description="True: the figure is within its threshold")
    figure: str = Field(description="The figure judged, e.g. the ground-contact probability")
    value: VerdictFigure = Field(None, description="The plan's value of the figure")
    threshold: VerdictFigure = Field(None, description="The limit the figure is judged against")
    words: str = Field(description="The reason in the crew's words")


class Verdict(Output):
    """Whether to fly the plan, and why: every check of request.verdict with its figure,
    value and threshold (flight/verdict.py)."""

    go: bool = Field(description="True: every check of request.verdict passed; fly it")
    reasons: list[VerdictReason] = Field(
        default_factory=list,
        description="One per check, the failed ones first, each naming the figure, its "
        "value and the threshold in words",
    )


class AbortGate(Output):
    """The last point of the approach from which the drop can still be called off: the
    loaded vehicle's pull-out (level, at the usable thrust, payload aboard, the plan's drag) from
    there keeps the minimum clearance; after it the drop is committed."""

    time_s: float = Field(description="When the gate is passed, seconds from the start")
    height_m: float = Field(description="Height above the terrain at the gate, m")
    position_m: Vec3 = Field(
        description="Where the gate is, ENU metres from the target on the ground"
    )
    pull_out_min_clearance_m: float = Field(
        description="Least height above the terrain of the pull-out begun at the gate, m "
        "(at least request.constraints.min_clearance_m)"
    )
