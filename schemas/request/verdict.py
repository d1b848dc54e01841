"""The go/no-go verdict's thresholds a request sets (the verdict a plan carries is in
``schemas.plan.decision``)."""

from typing import Literal

from pydantic import Field

from schemas.core.base import Strict

DEFAULT_MAX_GROUND_CONTACT_PROBABILITY = 0.01
"""The verdict's default bound on the ground-contact probability: 1 %, compared with the
closed loop's one-sided 95 % upper bound, so a plan of the default 500 samples with no
contact (upper bound 0.76 %) passes and one with a few does not."""


class VerdictSettings(Strict):
    """The thresholds of the plan's go/no-go verdict (docs/risk.md, "The verdict")."""

    max_ground_contact_probability: float = Field(
        DEFAULT_MAX_GROUND_CONTACT_PROBABILITY,
        gt=0.0,
        le=1.0,
        description="Go only if the closed loop's ground-contact probability (the upper end "
        "of its 95 % interval, risk.closed_loop) is at most this",
    )
    require_stuck_payload_survival: bool | None = Field(
        None,
        description="Go only if the verification's stuck-payload flight keeps off the "
        "terrain; null: required when safety.failsafe = stuck_payload",
    )
    require_flight_stack: Literal["px4", "ardupilot"] | None = Field(
        None,
        description="Go only if every parameter of this flight stack that caps the plan can "
        "be set to what it needs (flight_stack_limits.<stack>.settable); null: no check",
    )
    max_cep90_m: float | None = Field(
        None,
        gt=0.0,
        le=1000.0,
        description="Go only if the closed loop's CEP90 is at most this, m (the fire's "
        "size is the operator's to judge); null: no check",
    )
