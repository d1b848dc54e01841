"""Envelope figures, eqs. 3-5."""

from pydantic import Field

from schemas._base import Output, Strict
from schemas._request import Vehicle


class EnvelopeRequest(Strict):
    vehicle: Vehicle = Field(default_factory=Vehicle)
    payload_mass_kg: float = Field(0.85, ge=0.0, le=500.0)


class EnvelopeFigures(Output):
    """Flight envelope of one mass: eq. 3 (theta_nd), eq. 4 (v_nd), eq. 5 (v_max)."""

    mass_kg: float
    thrust_to_weight: float = Field(description="Usable thrust over weight")
    theta_nd_rad: float | None = Field(
        description="Max tilt that still holds altitude; None if T/W <= 1"
    )
    theta_nd_deg: float | None
    v_nd_mps: float | None = Field(description="Max level speed; None if T/W <= 1")
    v_max_mps: float = Field(description="Speed with thrust horizontal (falling)")


class EnvelopeResponse(Output):
    usable_thrust_n: float
    loaded: EnvelopeFigures
    unloaded: EnvelopeFigures
    note: str
