"""One sample of a sampled trajectory: the plan's, the failure branch's, the conventional drop's."""

from pydantic import Field

from schemas.core.base import Output, Vec3
from schemas.core.enums import StageName


class TrajectorySample(Output):
    t_s: float = Field(description="Seconds from the start of the manoeuvre")
    stage: StageName = Field(description="The stage this sample belongs to")
    position_m: Vec3 = Field(description="ENU metres from the target on the ground")
    velocity_mps: Vec3 = Field(description="ENU velocity over the ground, m/s")
    pitch_rad: float = Field(description="Pitch theta (eq. 6), rad; positive tilts thrust forward")
    pitch_ref_rad: float = Field(description="theta_ref, the commanded pitch of eq. 6, rad")
    thrust_n: float = Field(description="Total thrust of all motors, N")
    mass_kg: float = Field(description="Vehicle plus the payload still on board, kg")
