"""A plan as geometry: the stage-coloured path, its markers, the payload's arc.

Pure functions from a :class:`schemas.Plan` to points, colours and markers, in
the plan's own frame (ENU, origin at the target). The app places that frame at
the target on the site; nothing here talks to viser, so it is all unit-tested.

Colours follow the paper's Fig. 3: approach red, release green, recovery black.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

import schemas
from viewer.geometry import ballistics
from viewer.geometry.terrain import FloatArray, gradient, height, unit_vector
from viewer.geometry.trajectory import STAGES, Trajectory

Rgb = tuple[int, int, int]

STAGE_COLORS: dict[str, Rgb] = {
    "approach": (220, 30, 30),
    "release": (20, 170, 60),
    "recovery": (0, 0, 0),
}
"""Fig. 3 of the paper: approach red, release green, recovery black."""

ENTRY_COLOR: Rgb = (220, 30, 30)
RELEASE_COLOR: Rgb = (20, 170, 60)
PAYLOAD_COLOR: Rgb = (30, 120, 255)
IMPACT_COLOR: Rgb = (30, 120, 255)
CLEARANCE_COLOR: Rgb = (150, 40, 200)
FAILURE_WARNING_COLOR: Rgb = (255, 140, 0)
"""The release-failure path when it reaches the ground: a crash, so it must shout."""
FAILURE_SAFE_COLOR: Rgb = (150, 150, 150)
"""The release-failure path when the vehicle would recover even with the payload stuck."""
ABORT_GATE_COLOR: Rgb = (255, 200, 0)
"""Amber, as a caution light: the last point where the drop can be called off."""
STALE_COLOR: Rgb = (160, 160, 160)
"""A plan that is not for the current inputs: grey, whatever its stages."""
HEADING_ARROW_LENGTH_M = 8.0
FRAME_MARGIN = 1.15
"""How much farther back than a tight fit the side view stands (labels stick out)."""
UPHILL_SIDE_GRADE = 0.15
"""Above this rise towards the right of the heading, the side view moves to the left."""


@dataclass(frozen=True)
class Marker:
    """A point of interest: drawn as a small sphere with a label."""

    position_m: FloatArray
    color: Rgb
    label: str
    radius_m: float = 0.5


@dataclass(frozen=True)
class PlanGeometry:
    """Everything the 3D view draws for one plan, in the plan frame (target at origin).

    Attributes
    ----------
    path_segments : (N, 2, 3) consecutive trajectory samples.
    path_colors : (N, 2, 3) uint8 colour of each segment end, by the stage of its start.
    entry : the start of the manoeuvre.
    heading_arrow : (2, 3) from the entry along x_T = (sin psi, cos psi, 0).
    release : where the release mechanism fires.
    payload_arc : (M, 3) ideal ballistic path of the aimed (first) parcel; ends on the terrain.
    last_parcel_arc : (M, 3) the same for the last parcel of a gradual release, else None.
    impact : where the first parcel meets the terrain (end of ``payload_arc``).
    footprint_points : (K, 3) landing points of the parcels (gradual release), else None.
    footprint_centroid : the mass-weighted centroid of the footprint, else None.
    min_clearance : the point of minimum clearance above the terrain (verified).
    failure_segments : (F, 2, 3) the path flown with the payload stuck, else None.
    failure_color : warning colour when that path reaches the ground, grey when it recovers.
    failure_impact : where the stuck vehicle hits the terrain, else None.
    abort_gate : the last point from which the drop can be called off, else None.
    """

    path_segments: FloatArray
    path_colors: npt.NDArray[np.uint8]
    entry: Marker
    heading_arrow: FloatArray
    release: Marker | None
    payload_arc: FloatArray | None
    last_parcel_arc: FloatArray | None
    impact: Marker | None
    footprint_points: FloatArray | None
    footprint_centroid: Marker | None
    min_clearance: Marker | None
    failure_segments: FloatArray | None
    failure_color: Rgb
    failure_impact: Marker | None
    abort_gate: Marker | None = None


def plan_gradient(plan: schemas.Plan) -> FloatArray:
    """The terrain gradient r of the plan's own request."""
    terrain = plan.request.environment.terrain
    return gradient(terrain.grade_percent, terrain.uphill_bearing_deg)


def polyline_segments(points: npt.ArrayLike) -> FloatArray:
    """(N, 3) points as (N - 1, 2, 3) segments joining neighbours."""
    p = np.asarray(points, dtype=np.float64)
    return np.stack([p[:-1], p[1:]], axis=1)


def stage_path(trajectory: Trajectory) -> tuple[FloatArray, npt.NDArray[np.uint8]]:
    """The path as segments coloured by stage: each segment takes its start sample's stage."""
    segments = polyline_segments(trajectory.position_m)
    palette = np.array([STAGE_COLORS[name] for name in STAGES], dtype=np.uint8)
    colors = palette[trajectory.stage[:-1]]
    return segments, np.repeat(colors[:, None, :], 2, axis=1)


def heading_arrow(
    start_m: npt.ArrayLike, heading_deg: float, length_m: float = HEADING_ARROW_LENGTH_M
) -> FloatArray:
    """(2, 3) arrow from ``start_m`` along the heading's x_T = (sin psi, cos psi, 0)."""
    start = np.asarray(start_m, dtype=np.float64)
    x_t = unit_vector(heading_deg)
    return np.stack([start, start + length_m * np.array([x_t[0], x_t[1], 0.0])])


def clipped_at_impact(
    points: npt.ArrayLike, r: FloatArray, impact_m: npt.ArrayLike | None
) -> FloatArray:
    """A path cut where it first goes below the terrain, ending exactly at ``impact_m``.

    The service samples the stuck-payload path at 0.05 s, so its last sample
    may lie a little past the ground; the operator should see it end where the
    service says it hits.
    """
    p = np.asarray(points, dtype=np.float64)
    if impact_m is None:
        return p
    above = p[:, 2] - height(r, p[:, :2]) > 0.0
    below = np.flatnonzero(~above)
    kept = p if below.size == 0 else p[: max(int(below[0]), 1)]
    return np.concatenate([kept, np.asarray(impact_m, dtype=np.float64)[None, :]], axis=0)


def is_gradual(plan: schemas.Plan) -> bool:
    """True for a pump or a bucket: the payload leaves over time, so it has a footprint."""
    return plan.request.payload.release.model != "immediate"


def side_view(
    points_m: npt.ArrayLike,
    heading_deg: float,
    r: npt.ArrayLike = (0.0, 0.0),
    fov_rad: float = 1.0,
) -> tuple[FloatArray, FloatArray]:
    """Camera position and look-at point that show ``points_m`` from the side.

    As in the paper's Fig. 3, the vehicle moves from left to right: the camera
    stands to the right of the heading (along -y_T), square to the plane T and above,
    far enough back for the whole manoeuvre to fit the field of view
    ``fov_rad``. When the terrain (gradient ``r``) rises to the right, the
    camera moves to the downhill side instead and looks at the hillside: from
    up the slope it would look down on the path and flatten the dive.
    """
    p = np.asarray(points_m, dtype=np.float64).reshape(-1, 3)
    lo, hi = p.min(axis=0), p.max(axis=0)
    center = (lo + hi) / 2.0
    x_t = np.array([*unit_vector(heading_deg), 0.0])
    side = np.array([x_t[1], -x_t[0]])
    r = np.asarray(r, dtype=np.float64)
    elevation = 0.45
    if float(r @ side) > UPHILL_SIDE_GRADE:
        # Nearly level, so the hillside is the backdrop of the dive.
        side, elevation = -side, 0.15
    # Square to the plane T: the whole path at one depth, as in a figure.
    horizontal = side
    rise = max(float(r @ horizontal), 0.0)
    direction = np.array([*horizontal, elevation + rise])
    direction /= np.linalg.norm(direction)

    # Back off until every point is inside the frustum: a point at (x, y) on the
    # screen axes and s farther than the centre needs |x|, |y| <= (d + s) tan(fov/2).
    view = -direction
    screen_x = np.cross(view, [0.0, 0.0, 1.0])
    screen_x /= np.linalg.norm(screen_x)
    screen_y = np.cross(screen_x, view)
    offsets = p - center
    spread = np.maximum(np.abs(offsets @ screen_x), np.abs(offsets @ screen_y))
    needed = spread / math.tan(fov_rad / 2.0) - offsets @ view
    distance = FRAME_MARGIN * max(float(needed.max()), 10.0)
    return center + distance * direction, center


@dataclass(frozen=True)
class _ReleaseGeometry:
    """Where the payload goes: the release point, its arcs and the impact."""

    release: Marker | None = None
    payload_arc: FloatArray | None = None
    last_parcel_arc: FloatArray | None = None
    impact: Marker | None = None


@dataclass(frozen=True)
class _VerificationGeometry:
    """What the verification found: the closest point, and the stuck-payload path."""

    min_clearance: Marker | None = None
    failure_segments: FloatArray | None = None
    failure_color: Rgb = FAILURE_SAFE_COLOR
    failure_impact: Marker | None = None


def _release_geometry(
    plan: schemas.Plan, trajectory: Trajectory, r: FloatArray
) -> _ReleaseGeometry:
    """The release marker, the ideal arcs of the first (and last) parcel, the impact."""
    if plan.release is None:
        return _ReleaseGeometry()
    release_position = np.asarray(plan.release.position_m, dtype=np.float64)
    release = Marker(
        release_position,
        RELEASE_COLOR,
        f"release {plan.release.height_above_terrain_m:.1f} m",
    )
    payload_arc = ballistics.arc(release_position, plan.release.velocity_mps, r)
    last_parcel_arc = None
    if plan.release.end_time_s > plan.release.time_s:
        last_parcel_arc = ballistics.arc(
            trajectory.position_at(plan.release.end_time_s),
            trajectory.velocity_at(plan.release.end_time_s),
            r,
        )
    impact = Marker(payload_arc[-1], IMPACT_COLOR, "", radius_m=0.4)
    return _ReleaseGeometry(release, payload_arc, last_parcel_arc, impact)


def _footprint_geometry(plan: schemas.Plan) -> tuple[FloatArray | None, Marker | None]:
    """The parcels' landing points and their centroid, for a gradual release."""
    if plan.footprint is None or not is_gradual(plan):
        return None, None
    points = np.asarray(plan.footprint.parcels_m, dtype=np.float64).reshape(-1, 3)
    centroid = Marker(
        np.asarray(plan.footprint.centroid_m, dtype=np.float64),
        IMPACT_COLOR,
        f"centroid, spread {plan.footprint.spread_m:.1f} m",
        radius_m=0.35,
    )
    return points, centroid


def _verification_geometry(plan: schemas.Plan, r: FloatArray) -> _VerificationGeometry:
    """The point of minimum clearance, and the path flown with the payload stuck."""
    v = plan.verification
    if v is None:
        return _VerificationGeometry()
    min_clearance = Marker(
        np.asarray(v.min_clearance_position_m, dtype=np.float64),
        CLEARANCE_COLOR,
        f"min clearance {v.min_clearance_m:.1f} m",
        radius_m=0.4,
    )
    failure = v.release_failure
    impact_m = failure.impact_m if failure.hits_terrain else None
    failure_segments = None
    if len(failure.path_m) >= 2:
        failure_segments = polyline_segments(clipped_at_impact(failure.path_m, r, impact_m))
    if not failure.hits_terrain:
        return _VerificationGeometry(min_clearance, failure_segments)
    failure_impact = None
    if impact_m is not None:
        speed = failure.impact_speed_mps
        failure_impact = Marker(
            np.asarray(impact_m, dtype=np.float64),
            FAILURE_WARNING_COLOR,
            "payload stuck: crash" + (f" at {speed:.1f} m/s" if speed else ""),
            radius_m=0.6,
        )
    return _VerificationGeometry(
        min_clearance, failure_segments, FAILURE_WARNING_COLOR, failure_impact
    )


def abort_gate_marker(plan: schemas.Plan) -> Marker | None:
    """The abort gate on the path: amber, labelled with its time and height."""
    gate = plan.abort_gate
    if gate is None:
        return None
    return Marker(
        np.asarray(gate.position_m, dtype=np.float64),
        ABORT_GATE_COLOR,
        f"abort gate {gate.time_s:.2f} s, {gate.height_m:.1f} m",
        radius_m=0.55,
    )


def plan_geometry(plan: schemas.Plan) -> PlanGeometry:
    """Build the geometry of one plan. The plan must be optimal (have a trajectory)."""
    if plan.heading_deg is None or plan.entry is None or not plan.trajectory:
        raise ValueError(
            f"plan {plan.id or '(unsaved)'} is {plan.status} and has no path to draw"
            + (f": {plan.reason}" if plan.reason else "")
        )
    r = plan_gradient(plan)
    trajectory = Trajectory.from_plan(plan)
    path_segments, path_colors = stage_path(trajectory)
    entry_position = np.asarray(plan.entry.position_m, dtype=np.float64)
    released = _release_geometry(plan, trajectory, r)
    footprint_points, footprint_centroid = _footprint_geometry(plan)
    verified = _verification_geometry(plan, r)
    return PlanGeometry(
        path_segments=path_segments,
        path_colors=path_colors,
        entry=Marker(entry_position, ENTRY_COLOR, "entry"),
        heading_arrow=heading_arrow(entry_position, plan.heading_deg),
        release=released.release,
        payload_arc=released.payload_arc,
        last_parcel_arc=released.last_parcel_arc,
        impact=released.impact,
        footprint_points=footprint_points,
        footprint_centroid=footprint_centroid,
        min_clearance=verified.min_clearance,
        failure_segments=verified.failure_segments,
        failure_color=verified.failure_color,
        failure_impact=verified.failure_impact,
        abort_gate=abort_gate_marker(plan),
    )
