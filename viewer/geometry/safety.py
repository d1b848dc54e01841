"""A plan's safety as geometry: the stuck-payload branch, the fire plume, the conventional ghost.

Pure functions of a ``schemas.Plan`` (docs/design.md), in the plan's
frame (ENU, origin at the target on the terrain), so :mod:`viewer.views.safety`
only puts them on screen.

- **Stuck-payload branch**: with ``safety.failsafe = "stuck_payload"`` the plan
  carries ``failsafe_trajectory`` (the approach, then the branch the loaded
  vehicle flies from the release). The branch is drawn from the release on,
  marked as surviving or crashing by ``verification.survives_release_failure``
  (the independent re-flight with the payload aboard), and labelled at its
  lowest point over the terrain: that point decides whether it survives.
- **Plume**: the fire zone the plan's ``exposure`` was measured against (the
  radius the service used, the request's or its default, and the plume
  height), a cylinder about the target from the terrain up to the plume top.
- **Conventional ghost**: ``conventional.trajectory``, the drop inside the safe
  envelope of eqs. 3-5 for the same scenario, as a thin cross-shaped ribbon
  (two bands, upright and flat) so a translucent mesh can draw it: viser's
  line segments have no opacity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

import schemas
from viewer.geometry import manoeuvre, terrain
from viewer.geometry.terrain import FloatArray

Rgb = tuple[int, int, int]
Mesh = tuple[FloatArray, npt.NDArray[np.uint32]]
"""(vertices (V, 3), faces (F, 3)) of a triangle mesh."""

FAILSAFE_SURVIVES_COLOR: Rgb = (0, 150, 136)
"""Teal: the branch the vehicle flies if the payload sticks, and it keeps off the terrain."""
FAILSAFE_CRASH_COLOR: Rgb = (200, 0, 90)
"""Crimson: the branch, but the re-flight with the payload aboard touches the terrain."""
FAILSAFE_UNVERIFIED_COLOR: Rgb = (120, 120, 120)
BEAD_EVERY_S = 0.2
"""The branch carries a bead every 0.2 s: its own style beside the plain lines of the plan."""
PLUME_COLOR: Rgb = (235, 80, 20)
PLUME_SEGMENTS = 48
CONVENTIONAL_COLOR: Rgb = (90, 90, 200)
GHOST_HALF_WIDTH_M = 0.12
"""Half the ghost ribbon's width: thin beside the plan's 4-pixel path at the usual zoom."""


@dataclass(frozen=True)
class FailsafeBranch:
    """The stuck-payload branch of a failsafe plan, ready to draw.

    Attributes
    ----------
    points_m : (N, 3) from the release state on, along the branch.
    beads_m : (K, 3) points every :data:`BEAD_EVERY_S` along it.
    survives : the verification's verdict (None: the plan was not verified).
    color : teal when it survives, crimson when it crashes, grey unverified.
    lowest_m : the branch's lowest point above the terrain, where the label hangs.
    lowest_clearance_m : its height above the terrain there.
    label : e.g. ``stuck payload: survives, re-flown 2.7 m clear``.
    """

    points_m: FloatArray
    beads_m: FloatArray
    survives: bool | None
    color: Rgb
    lowest_m: FloatArray
    lowest_clearance_m: float
    label: str


def branch_samples(plan: schemas.Plan) -> list[schemas.TrajectorySample]:
    """The samples of ``failsafe_trajectory`` from the release on: the last shared
    sample (the release state, where the branch starts) and every ``failsafe`` one."""
    samples = plan.failsafe_trajectory or []
    first = next((k for k, s in enumerate(samples) if s.stage == "failsafe"), None)
    if first is None:
        return []
    return samples[max(first - 1, 0) :]


def failsafe_branch(plan: schemas.Plan) -> FailsafeBranch | None:
    """The branch of a plan with ``failsafe_trajectory``; None for a plain plan."""
    samples = branch_samples(plan)
    if len(samples) < 2:
        return None
    points = np.array([s.position_m for s in samples], dtype=np.float64)
    times = np.array([s.t_s for s in samples], dtype=np.float64)
    bead_times = np.arange(times[0], times[-1] + 1e-9, BEAD_EVERY_S)
    beads = np.stack([np.interp(bead_times, times, points[:, k]) for k in range(3)], axis=1)
    clearance = points[:, 2] - terrain.height(manoeuvre.plan_gradient(plan), points[:, :2])
    k = int(np.argmin(clearance))
    v = plan.verification
    survives = None if v is None else v.survives_release_failure
    if v is None:
        color, verdict = FAILSAFE_UNVERIFIED_COLOR, "not verified"
    elif v.survives_release_failure:
        # The re-flight's clearance, as the summary gives it: the verdict is the re-flight's
        # (the planned branch's own least clearance is the OCP's h_min, 3.0 m by design).
        refly = v.release_failure.min_clearance_m
        color, verdict = FAILSAFE_SURVIVES_COLOR, f"survives, re-flown {refly:.1f} m clear"
    else:
        color, verdict = FAILSAFE_CRASH_COLOR, "⚠ crashes in the re-flight"
    return FailsafeBranch(
        points, beads, survives, color, points[k], float(clearance[k]), f"stuck payload: {verdict}"
    )


def plume_mesh(
    plan: schemas.Plan, segments: int = PLUME_SEGMENTS
) -> tuple[Mesh, float, float] | None:
    """The fire zone of the plan's exposure as a closed cylinder on the terrain.

    Returns the mesh (wall and lid; the wall's foot follows the slope, its top is
    ``plume_height_m`` above the ground under it), the radius and the plume
    height; None when the plan has no exposure (not optimal).
    """
    exposure = plan.exposure
    if exposure is None:
        return None
    radius, plume = exposure.radius_m, exposure.plume_height_m
    angle = np.linspace(0.0, 2.0 * math.pi, segments, endpoint=False)
    xy = radius * np.stack([np.sin(angle), np.cos(angle)], axis=1)
    foot = terrain.on_terrain(manoeuvre.plan_gradient(plan), xy)
    top = foot + [0.0, 0.0, plume]
    centre = np.array([[0.0, 0.0, plume]])  # above the target, which is at the origin
    vertices = np.concatenate([foot, top, centre])
    i = np.arange(segments)
    j = (i + 1) % segments
    wall = np.concatenate(
        [np.stack([i, j, segments + i], axis=1), np.stack([j, segments + j, segments + i], axis=1)]
    )
    lid = np.stack([segments + i, segments + j, np.full(segments, 2 * segments)], axis=1)
    return (vertices, np.concatenate([wall, lid]).astype(np.uint32)), radius, plume


def conventional_path(plan: schemas.Plan) -> FloatArray | None:
    """(N, 3) the conventional drop's samples, when it was planned with its trajectory."""
    conventional = plan.conventional
    if conventional is None or conventional.status != "optimal":
        return None
    samples = conventional.trajectory or []
    if len(samples) < 2:
        return None
    return np.array([s.position_m for s in samples], dtype=np.float64)


def ribbon_cross(points_m: npt.ArrayLike, half_width_m: float = GHOST_HALF_WIDTH_M) -> Mesh:
    """A thin tube-like mesh along a polyline: an upright and a flat band, crossed.

    The flat band's width is horizontal and square to the path's own horizontal
    direction, so the ghost reads from above as well as from the side.
    """
    p = np.asarray(points_m, dtype=np.float64)
    step = np.gradient(p[:, :2], axis=0)
    norm = np.linalg.norm(step, axis=1, keepdims=True)
    along = np.divide(step, norm, out=np.tile([1.0, 0.0], (len(p), 1)), where=norm > 1e-9)
    side = np.concatenate([-along[:, 1:2], along[:, 0:1], np.zeros((len(p), 1))], axis=1)
    up = np.array([0.0, 0.0, 1.0])
    n = len(p)
    vertices = np.concatenate(
        [
            p + half_width_m * up,
            p - half_width_m * up,
            p + half_width_m * side,
            p - half_width_m * side,
        ]
    )
    i = np.arange(n - 1)
    faces = []
    for a, b in ((0, n), (2 * n, 3 * n)):  # each band joins two offset copies of the path
        faces += [
            np.stack([a + i, a + i + 1, b + i], axis=1),
            np.stack([a + i + 1, b + i + 1, b + i], axis=1),
        ]
    return vertices, np.concatenate(faces).astype(np.uint32)


def conventional_release(plan: schemas.Plan) -> FloatArray | None:
    """Where the conventional drop releases, ENU about the target."""
    c = plan.conventional
    if c is None or c.release is None:
        return None
    return np.asarray(c.release.position_m, dtype=np.float64)
