"""A flight of a plan as geometry: the flown path over the planned one, where it landed.

The executor's report (``schemas.FlightReport``) carries the flown track at 10 Hz, ENU
about the target like the plan's own trajectory, and the payload's predicted landing from
the state the release was led to. This puts both in the plan's frame at the target.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import schemas
from viewer.geometry.manoeuvre import Rgb, polyline_segments
from viewer.geometry.terrain import FloatArray

FLOWN_COLOR: Rgb = (255, 0, 200)
"""Magenta: no stage, plan, payload or warning colour is near it."""

FLOWN_LABEL = "flown"


@dataclass(frozen=True)
class FlownGeometry:
    """What a flight draws.

    Attributes
    ----------
    positions_m : (N, 3) the flown track, ENU about the target.
    segments : (N - 1, 2, 3) the line segments between consecutive samples.
    label_at_m : (3,) where the "flown" label hangs: the flown sample farthest from the
        planned path (where the two lines are told apart best), lifted half a metre.
    landing_m : (3,) the payload's predicted landing, or None without a release.
    miss_m : its horizontal distance from the target, or None.
    """

    positions_m: FloatArray
    segments: FloatArray
    label_at_m: FloatArray
    landing_m: FloatArray | None
    miss_m: float | None


def flown_geometry(
    report: schemas.FlightReport, planned_m: FloatArray | None = None
) -> FlownGeometry | None:
    """The flight's track and landing; None when it has fewer than two samples.

    ``planned_m`` (M, 3): the plan's path, to hang the label where the flight left it most.
    """
    if len(report.flown) < 2:
        return None
    positions = np.array([sample.position_m for sample in report.flown], dtype=np.float64)
    at = positions[len(positions) // 2]
    if planned_m is not None and len(planned_m):
        gaps = np.linalg.norm(positions[:, None, :] - planned_m[None, :, :], axis=-1).min(axis=1)
        at = positions[int(np.argmax(gaps))]
    landing = report.release.predicted_landing_m
    return FlownGeometry(
        positions_m=positions,
        segments=polyline_segments(positions),
        label_at_m=at + np.array([0.0, 0.0, 0.5]),
        landing_m=None if landing is None else np.array(landing, dtype=np.float64),
        miss_m=report.release.predicted_miss_m,
    )
