"""The payload aboard after the release fires, per sample: the plan's release model (eqs. 8-11).

The release starts at a time of its own in every sample (latency, jitter,
the trigger), and the payload's mass is a sample's own too, so the law is a
function of the time since that start and of the sample's payload:

- a release without a stage (the immediate one, eq. 8): all of it leaves at
  the start;
- a release stage: the planned outflow curve (the plan's masses at the release
  nodes, so the felt gravity g + dv_z/dt as planned), its time axis scaled by
  the model's :meth:`~planner.model.release.base.ReleaseModel.outflow_time_scale`
  for the sample's payload: the pump's m / m_planned makes eq. 9's constant
  flow exact; the bucket's sqrt(m / m_planned) is exact for eq. 11 under a
  constant felt gravity. We do not integrate eq. 11 along each sampled
  flight: its felt gravity differs from the plan's by the few per cent of the
  thrust error, which moves the outflow by far less than the gust and timing
  errors move the vehicle.

Within a simulation step the vehicle's 1/m is the step's mean: exact for the
step of eq. 8, the midpoint value for the smooth laws.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from planner.report.manoeuvre import Manoeuvre


def unscaled(payload: np.ndarray, planned_kg: float) -> np.ndarray:
    """The planned curve as it is, whatever the payload."""
    return np.ones_like(payload)


@dataclass(frozen=True)
class ReleaseLaw:
    """Payload aboard against time since the release started, for any payload mass.

    Attributes
    ----------
    gradual : whether the payload leaves over a release stage (pump, bucket), not at once.
    planned_payload_kg : m_pyld as planned.
    elapsed_s, share_left : the planned outflow curve (release nodes): time
        since t_rel and the share of the payload still aboard.
    time_scale : (payload array, planned kg) -> the factor on the curve's time axis
        (the release model's ``outflow_time_scale``).
    """

    gradual: bool
    planned_payload_kg: float
    elapsed_s: np.ndarray
    share_left: np.ndarray
    time_scale: Callable[[np.ndarray, float], np.ndarray] = unscaled

    def aboard(
        self, t: float | np.ndarray, release_time: np.ndarray, payload: np.ndarray
    ) -> np.ndarray:
        """Payload aboard (kg) at time ``t``; ``release_time`` inf: not released yet."""
        elapsed = t - release_time
        if not self.gradual:
            return np.where(elapsed < 0.0, payload, 0.0)
        # A drawn payload of 0 kg scales the curve's time by 0: nothing is aboard anyway.
        scale = np.maximum(self.time_scale(payload, self.planned_payload_kg), 1e-12)
        elapsed = elapsed / scale
        return payload * np.interp(elapsed, self.elapsed_s, self.share_left, left=1.0, right=0.0)

    def inverse_mass(
        self,
        t0: float | np.ndarray,
        dt: float | np.ndarray,
        release_time: np.ndarray,
        payload: np.ndarray,
        vehicle_mass,
    ) -> np.ndarray:
        """The mean of 1/m over the step [t0, t0 + dt] (1/kg); ``t0`` and ``dt`` arrays: a
        step per column."""
        if not self.gradual:
            loaded = np.clip((release_time - t0) / dt, 0.0, 1.0)
            return loaded / (vehicle_mass + payload) + (1.0 - loaded) / vehicle_mass
        return 1.0 / (vehicle_mass + self.aboard(t0 + 0.5 * dt, release_time, payload))


def release_law(plan: Manoeuvre) -> ReleaseLaw:
    """The release law of ``plan``'s release model, with the plan's outflow curve."""
    release = plan.scenario.payload.release
    payload = plan.scenario.payload.mass_kg
    k0, n_rel = plan.release_node, plan.shape.release
    elapsed = plan.node_times[k0 : k0 + n_rel + 1] - plan.node_times[k0]
    left = plan.node_mass[k0 : k0 + n_rel + 1] - plan.scenario.vehicle.mass_kg
    if n_rel == 0:
        elapsed, left = np.array([0.0]), np.array([0.0])
    return ReleaseLaw(
        gradual=n_rel > 0,
        planned_payload_kg=payload,
        elapsed_s=elapsed,
        share_left=np.clip(left / payload, 0.0, 1.0),
        time_scale=release.outflow_time_scale,
    )
