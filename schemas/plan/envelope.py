"""Envelope figures, eqs. 3-5."""

from pydantic import ConfigDict, Field

from schemas.core.base import Output, Strict
from schemas.request.plan_request import Vehicle


class EnvelopeRequest(Strict):
    """A vehicle and a payload mass: the envelope figures of eqs. 3-5."""

    model_config = ConfigDict(json_schema_extra={"examples": [{"payload_mass_kg": 0.85}]})

    vehicle: Vehicle = Field(
        default_factory=Vehicle,
        description="The multicopter without payload (default: the paper's)",
    )
    payload_mass_kg: float = Field(0.85, ge=0.0, le=500.0, description="m_pyld, kg")


class EnvelopeFigures(Output):
    """Flight envelope of one mass: eq. 3 (theta_nd), eq. 4 (v_nd), eq. 5 (v_max)."""

    mass_kg: float = Field(description="Total mass of this case, kg")
    thrust_to_weight: float = Field(description="Usable thrust over weight")
    theta_nd_rad: float | None = Field(
        description="Max tilt that still holds altitude; None if T/W <= 1"
    )
    theta_nd_deg: float | None = Field(
        description="theta_nd (eq. 4), deg: steepest pitch holding height; null if no hover"
    )
    v_nd_mps: float | None = Field(description="Max level speed; None if T/W <= 1")
    v_max_mps: float = Field(description="Speed with thrust horizontal (falling)")


class EnvelopeResponse(Output):
    usable_thrust_n: float = Field(
        description="Thrust the planner may use, N (max_thrust_n times usable_thrust_fraction)"
    )
    loaded: EnvelopeFigures = Field(description="The figures with the payload on board")
    unloaded: EnvelopeFigures = Field(description="The figures after the release")
    note: str = Field(description="How to read the figures, in words")
