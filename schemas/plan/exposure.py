"""What a plan reports about the fire zone: its exposure, and the conventional drop of the
same scenario with the same figures."""

from pydantic import Field

from schemas.core.base import Output
from schemas.plan.risk_figures import Risk
from schemas.plan.trajectory import TrajectorySample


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
