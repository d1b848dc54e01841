"""The fire zone of a request and what a plan reports about it.

The zone is a vertical cylinder about the target: ``radius_m`` horizontally,
from the terrain up to ``plume_height_m`` above it (the hot plume). Every
optimal plan reports its ``exposure`` to it, and ``conventional``: the drop of
the paper's introduction (inside the safe envelope of eqs. 3-5) for the same
scenario, with the same figures, so a crew sees what the aggressive dive saves.
"""

from pydantic import Field

from schemas._base import Output, Strict
from schemas._risk import Risk
from schemas._trajectory import TrajectorySample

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


class Exposure(Output):
    """A sampled trajectory against the fire zone (planner.report.exposure)."""

    radius_m: float = Field(description="The zone's radius used (the request's or the default)")
    plume_height_m: float = Field(description="The plume's height above the terrain used")
    time_in_zone_s: float = Field(
        description="Time inside the cylinder (within radius_m of the target, below the plume top)"
    )
    lowest_height_m: float | None = Field(
        description="Lowest height above the terrain while within radius_m; none: never over it"
    )
    peak_speed_mps: float | None = Field(
        description="Highest ground speed inside the cylinder; none: never inside"
    )
    entered: bool = Field(description="Whether the trajectory enters the cylinder at all")
    time_after_end_s: float = Field(
        0.0,
        description=(
            "Of time_in_zone_s, the part after the plan's end: a plan that ends inside the "
            "zone leaves it on its terminal velocity, held"
        ),
    )


class ConventionalRelease(Output):
    """The conventional drop's release point (as the plan's ``release``, fewer fields)."""

    time_s: float = Field(description="t_rel: seconds from the start of the manoeuvre")
    position_m: list[float] = Field(description="Release point, ENU metres from the target")
    velocity_mps: list[float] = Field(description="Velocity at release, ENU m/s")
    height_above_terrain_m: float = Field(description="Height of the release above the terrain")
    horizontal_distance_m: float = Field(description="From the release point to the target")
    fall_time_s: float = Field(description="t_ff of the aimed parcel")
    speed_mps: float = Field(description="Ground speed at release (at most v_nd)")


class ConventionalPlan(Output):
    """The drop of the paper's introduction, planned by firedrop for the same scenario:
    pitch at most theta_nd (eq. 3) and ground speed at most v_nd (eq. 4) at every node,
    released on the ballistic condition G."""

    status: str = Field(description="optimal, infeasible or solver_failed")
    reason: str | None = Field(None, description="Why there is no conventional drop, in words")
    heading_deg: float | None = Field(None, description="Its heading, compass degrees")
    cost: float | None = Field(None, description="J of eq. 15 with the request's weights")
    duration_s: float | None = Field(None, description="t_f of the conventional drop")
    release: ConventionalRelease | None = Field(None, description="Its release")
    exposure: Exposure | None = Field(None, description="Its exposure to the same zone")
    peak_speed_mps: float | None = Field(
        None, description="Highest ground speed of its sampled trajectory (at most v_nd)"
    )
    miss_distance_m: float | None = Field(
        None, description="The independent re-flight's miss distance of the aimed parcel"
    )
    risk: Risk | None = Field(None, description="Its dispersion, with the request's risk settings")
    trajectory: list[TrajectorySample] | None = Field(
        None, description="Its samples at the plan's dt_s (request.conventional.trajectory)"
    )
