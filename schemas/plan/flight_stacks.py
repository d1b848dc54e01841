"""What a plan asks of PX4 and ArduPilot: each parameter needed against its default."""

from pydantic import Field

from schemas.core.base import Output
from schemas.core.enums import ParameterBound


class StackParameter(Output):
    name: str = Field(description="The autopilot's parameter name")
    quantity: str = Field(description="What it caps: a key of FlightStackLimits.needed")
    unit: str = Field(description="The parameter's own unit (cdeg, cm/s, m/s, ...)")
    needed: float = Field(
        description="The plan's peak (a cap) or least value (a floor), in the parameter's unit"
    )
    default: float = Field(description="The stack's default in the release named")
    default_suffices: bool = Field(description="Whether the default value lets the plan fly")
    recommended: float = Field(description="needed x margin, at least the default, in range")
    range_min: float | None = Field(
        None, description="The parameter's smallest allowed value, if it has one"
    )
    range_max: float | None = Field(
        None, description="The parameter's largest allowed value, if it has one"
    )
    within_range: bool = Field(description="False: even the range's end caps the plan")
    caps_setpoints: bool = Field(description="Whether it limits the setpoints in this mode")
    note: str = Field("", description="What to know when setting it")
    bound: ParameterBound = Field(
        "cap",
        description="cap: the plan's value must be at most the parameter (needed is the "
        "plan's peak); floor: at least it (needed is the plan's least, e.g. MPC_THR_MIN)",
    )


class StackLimits(Output):
    release: str = Field(description="The release the defaults are taken from")
    mode: str = Field(description="The flight mode the setpoints are for")
    parameters: list[StackParameter] = Field(description="The parameters that bound the plan")
    defaults_suffice: bool = Field(
        description="Whether the stack's defaults fly the plan unchanged"
    )
    settable: bool = Field(description="Every capping parameter's range admits the plan")


class FlightStackLimits(Output):
    """Computed from the plan's trajectory (flight/stacks/limits.py)."""

    needed: dict[str, float] = Field(
        description="What the plan needs, by quantity (speeds m/s, angles deg, accelerations m/s^2)"
    )
    margin: float = Field(
        description="Factor on the plan's peaks before comparing with a parameter"
    )
    px4: StackLimits = Field(description="PX4 v1.15 parameters")
    ardupilot: StackLimits = Field(description="ArduPilot Copter 4.5 parameters")
