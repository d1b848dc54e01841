"""A plan's sampled trajectory as numpy arrays, with interpolation in time.

The service samples the manoeuvre at a fixed dt (``Plan.dt_s``); the scene,
the plots and the animation all read the same arrays from here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

import schemas

STAGES = ("approach", "release", "recovery")


@dataclass(frozen=True)
class Trajectory:
    """The samples of one plan, ENU about the target.

    Attributes
    ----------
    t_s : (N,) time since the entry, seconds.
    stage : (N,) index into :data:`STAGES`.
    position_m : (N, 3) ENU position.
    velocity_mps : (N, 3) ENU velocity.
    pitch_rad : (N,) theta, the pitch in the plane T (eq. 6).
    pitch_ref_rad : (N,) theta_ref, the commanded pitch.
    thrust_n : (N,) f_th.
    mass_kg : (N,) total mass, vehicle plus what is left of the payload.
    """

    t_s: npt.NDArray[np.float64]
    stage: npt.NDArray[np.int64]
    position_m: npt.NDArray[np.float64]
    velocity_mps: npt.NDArray[np.float64]
    pitch_rad: npt.NDArray[np.float64]
    pitch_ref_rad: npt.NDArray[np.float64]
    thrust_n: npt.NDArray[np.float64]
    mass_kg: npt.NDArray[np.float64]

    @classmethod
    def from_plan(cls, plan: schemas.Plan) -> Trajectory:
        samples = plan.trajectory
        if len(samples) < 2:
            raise ValueError(
                f"plan {plan.id or '(unsaved)'} has {len(samples)} trajectory samples; "
                "a path needs at least 2"
            )
        return cls(
            t_s=np.array([s.t_s for s in samples]),
            stage=np.array([STAGES.index(s.stage) for s in samples]),
            position_m=np.array([s.position_m for s in samples]),
            velocity_mps=np.array([s.velocity_mps for s in samples]),
            pitch_rad=np.array([s.pitch_rad for s in samples]),
            pitch_ref_rad=np.array([s.pitch_ref_rad for s in samples]),
            thrust_n=np.array([s.thrust_n for s in samples]),
            mass_kg=np.array([s.mass_kg for s in samples]),
        )

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0])

    @property
    def horizontal_speed_mps(self) -> npt.NDArray[np.float64]:
        return np.linalg.norm(self.velocity_mps[:, :2], axis=-1)

    def position_at(self, t: float) -> npt.NDArray[np.float64]:
        """ENU position at time ``t``, linear between samples, held at the ends."""
        return np.array([np.interp(t, self.t_s, self.position_m[:, k]) for k in range(3)])

    def velocity_at(self, t: float) -> npt.NDArray[np.float64]:
        return np.array([np.interp(t, self.t_s, self.velocity_mps[:, k]) for k in range(3)])

    def pitch_at(self, t: float) -> float:
        return float(np.interp(t, self.t_s, self.pitch_rad))

    def mass_at(self, t: float) -> float:
        return float(np.interp(t, self.t_s, self.mass_kg))
