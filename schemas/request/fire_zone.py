"""The fire zone of a request, and whether the plan carries the conventional drop (what a
plan reports about both is in ``schemas.plan.exposure``).

The zone is a vertical cylinder about the target: ``radius_m`` horizontally,
from the terrain up to ``plume_height_m`` above it (the hot plume). Every
optimal plan reports its ``exposure`` to it, and ``conventional``: the drop of
the paper's introduction (inside the safe envelope of eqs. 3-5) for the same
scenario, with the same figures, so a crew sees what the aggressive dive saves.
"""

from pydantic import Field

from schemas.core.base import Strict

DEFAULT_PLUME_HEIGHT_M = 15.0
"""The plume's height above the terrain when the request gives none: above the
paper's measured release (12.4 m) and below its 25 m start."""
FIRE_MARGIN_M = 5.0
"""The default radius beyond half the footprint (see ``FireZone.radius_m``)."""


class FireZone(Strict):
    """The fire the payload is dropped on, as a cylinder about the target."""

    radius_m: float | None = Field(
        None,
        gt=0.0,
        le=500.0,
        description=(
            "Horizontal radius of the zone about the target. Default: half the footprint a "
            "release at the envelope speed v_nd (eq. 4) lays down (v_nd times the release "
            "duration: the pump's m/flow of eq. 9, the release model's guess otherwise, 0 for "
            "the immediate release of eq. 8) plus 5 m. The zone is fixed before planning, "
            "so the aggressive and the conventional drop meet the same zone"
        ),
    )
    plume_height_m: float = Field(
        DEFAULT_PLUME_HEIGHT_M,
        gt=0.0,
        le=1000.0,
        description="Height of the hot plume above the terrain: the zone's cylinder's top",
    )
    keep_out: bool = Field(
        False,
        description=(
            "The release and the recovery may not enter the plume volume (the cylinder of "
            "radius_m up to plume_height_m above the terrain): a constraint of the OCP on "
            "every node from the release on"
        ),
    )


class ConventionalSettings(Strict):
    """Whether and how the plan carries the conventional drop."""

    enabled: bool = Field(
        True,
        description=(
            "Plan the conventional drop for comparison (a second plan: about as long again); "
            "re-plans never do"
        ),
    )
    trajectory: bool = Field(
        True, description="Carry the conventional drop's trajectory, sampled at the plan's dt_s"
    )
