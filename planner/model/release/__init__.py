"""Release models: how the mass leaves the vehicle (eqs. 8-11), one class each.

- immediate (eq. 8): a mass step at t_rel; the release stage has no length.
- pump (eq. 9): constant outflow; the stage lasts m_pyld / flow.
- bucket (eq. 11): Torricelli outflow through a hole, driven by g + dv_z/dt.

Each is a :class:`ReleaseModel` (:mod:`planner.model.release.base`) registered
under its name; a further model is a class of its own, registered with
:func:`register_release_model`, and the rest of the planner needs no edit.
"""

from planner.model.release.base import (
    Actuator,
    Aim,
    PayloadParameters,
    PayloadValues,
    PlaneDynamics,
    ReleaseDefaults,
    ReleaseModel,
    register_release_model,
    release_from_fields,
    release_intervals,
    release_model_class,
    release_model_names,
)
from planner.model.release.bucket import (
    BucketRelease,
    bucket_drain_time_s,
    bucket_outflow_kg_per_s,
    bucket_sqrt_rate,
)
from planner.model.release.immediate import ImmediateRelease
from planner.model.release.pump import PumpRelease, pump_duration_s

Release = ReleaseModel
"""The type of ``Payload.release``: any registered release model."""

RELEASE_MODELS = (ImmediateRelease.model, PumpRelease.model, BucketRelease.model)
"""The built-in models' names, the ones the solver cache and the warm-up prepare."""

__all__ = [
    "RELEASE_MODELS",
    "Actuator",
    "Aim",
    "BucketRelease",
    "ImmediateRelease",
    "PayloadParameters",
    "PayloadValues",
    "PlaneDynamics",
    "PumpRelease",
    "Release",
    "ReleaseDefaults",
    "ReleaseModel",
    "bucket_drain_time_s",
    "bucket_outflow_kg_per_s",
    "bucket_sqrt_rate",
    "pump_duration_s",
    "register_release_model",
    "release_from_fields",
    "release_intervals",
    "release_model_class",
    "release_model_names",
]
