"""The terrain plane around the target: its mesh, grid, compass, fire ring and ray picking.

The site frame is ENU (x east, y north, z up, metres) with its origin on the
ground; the terrain is the plane through it with gradient
``r = grade/100 * (sin b, cos b)``, b the bearing of steepest ascent, so the
terrain height is ``z = r . (x, y)`` (see DESIGN.md, "Frames and units"). A
target placed anywhere on this plane sees the same plane through itself, which
is what the planner assumes.

Every function here is pure: numbers in, numpy arrays out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

TERRAIN_COLOR = (206, 198, 152)
"""Dry grass: light enough that the black recovery stage stands out on it."""

GRID_COLOR = (120, 112, 84)
FIRE_RING_COLOR = (235, 80, 20)
COMPASS_POINTS = (("N", 0.0), ("E", 90.0), ("S", 180.0), ("W", 270.0))


def unit_vector(bearing_deg: float) -> FloatArray:
    """Horizontal unit vector (east, north) of a compass bearing."""
    psi = math.radians(bearing_deg)
    return np.array([math.sin(psi), math.cos(psi)])


def gradient(grade_percent: float, uphill_bearing_deg: float) -> FloatArray:
    """The terrain gradient r = dz/d(x, y): grade/100 along the uphill bearing."""
    return grade_percent / 100.0 * unit_vector(uphill_bearing_deg)


def height(r: FloatArray, xy: npt.ArrayLike) -> FloatArray:
    """Terrain height z = r . (x, y) at horizontal points ``xy`` of shape (..., 2)."""
    return np.asarray(xy, dtype=np.float64) @ np.asarray(r, dtype=np.float64)


def on_terrain(r: FloatArray, xy: npt.ArrayLike, lift_m: float = 0.0) -> FloatArray:
    """Lift horizontal points (..., 2) onto the terrain, ``lift_m`` above it: shape (..., 3)."""
    xy = np.asarray(xy, dtype=np.float64)
    z = height(r, xy) + lift_m
    return np.concatenate([xy, z[..., None]], axis=-1)


@dataclass(frozen=True)
class TerrainMesh:
    """A triangulated square patch of the terrain plane.

    Attributes
    ----------
    vertices : (V, 3) ENU vertex positions, metres.
    faces : (F, 3) vertex indices, counter-clockwise seen from above.
    """

    vertices: FloatArray
    faces: npt.NDArray[np.int64]


def terrain_mesh(
    r: FloatArray, center_xy: npt.ArrayLike, half_size_m: float, cells: int = 8
) -> TerrainMesh:
    """The terrain as a ``cells`` x ``cells`` grid of quads, centred on ``center_xy``.

    A plane needs only two triangles, but a few cells keep the lighting and the
    depth buffer well behaved on a software renderer.
    """
    cx, cy = np.asarray(center_xy, dtype=np.float64)
    ticks = np.linspace(-half_size_m, half_size_m, cells + 1)
    gx, gy = np.meshgrid(cx + ticks, cy + ticks, indexing="xy")
    xy = np.stack([gx.ravel(), gy.ravel()], axis=-1)
    vertices = on_terrain(r, xy)

    # Vertex (i, j) is column i (east) of row j (north): index j * (cells + 1) + i.
    n = cells + 1
    i, j = np.meshgrid(np.arange(cells), np.arange(cells), indexing="xy")
    sw = (j * n + i).ravel()
    se, nw, ne = sw + 1, sw + n, sw + n + 1
    faces = np.concatenate(
        [np.stack([sw, se, ne], axis=-1), np.stack([sw, ne, nw], axis=-1)], axis=0
    )
    return TerrainMesh(vertices=vertices, faces=faces.astype(np.int64))


def grid_lines(
    r: FloatArray,
    center_xy: npt.ArrayLike,
    half_size_m: float,
    spacing_m: float = 10.0,
    lift_m: float = 0.05,
) -> FloatArray:
    """Grid lines drawn on the sloped terrain, as (N, 2, 3) segments.

    Lines run east-west and north-south at multiples of ``spacing_m`` in the site
    frame, so the grid stays put when the target moves. They sit ``lift_m``
    above the terrain so the depth test does not hide them in it.
    """
    cx, cy = np.asarray(center_xy, dtype=np.float64)
    segments = []
    for axis, c in ((0, cx), (1, cy)):
        first = math.ceil((c - half_size_m) / spacing_m) * spacing_m
        for s in np.arange(first, c + half_size_m + 1e-9, spacing_m):
            if axis == 0:
                ends = [(s, cy - half_size_m), (s, cy + half_size_m)]
            else:
                ends = [(cx - half_size_m, s), (cx + half_size_m, s)]
            segments.append(on_terrain(r, ends, lift_m))
    return np.array(segments, dtype=np.float64).reshape(-1, 2, 3)


def ring(
    r: FloatArray,
    center_xy: npt.ArrayLike,
    radius_m: float,
    segments: int = 72,
    lift_m: float = 0.08,
) -> FloatArray:
    """A circle of horizontal radius ``radius_m`` lying on the terrain: (N, 2, 3) segments.

    Used for the fire zone around the target.
    """
    angles = np.linspace(0.0, 2.0 * math.pi, segments + 1)
    xy = np.asarray(center_xy, dtype=np.float64) + radius_m * np.stack(
        [np.sin(angles), np.cos(angles)], axis=-1
    )
    points = on_terrain(r, xy, lift_m)
    return np.stack([points[:-1], points[1:]], axis=1)


def compass_labels(
    r: FloatArray, center_xy: npt.ArrayLike, radius_m: float, lift_m: float = 1.0
) -> list[tuple[str, FloatArray]]:
    """The four compass letters at ``radius_m`` from the centre, just above the terrain."""
    center = np.asarray(center_xy, dtype=np.float64)
    return [
        (letter, on_terrain(r, center + radius_m * unit_vector(bearing), lift_m))
        for letter, bearing in COMPASS_POINTS
    ]


def uphill_arrow(
    r: FloatArray, center_xy: npt.ArrayLike, length_m: float, lift_m: float = 0.3
) -> FloatArray | None:
    """An arrow on the terrain pointing uphill from ``center_xy``: (2, 3), or None if flat."""
    grade = float(np.linalg.norm(r))
    if grade < 1e-9:
        return None
    start = np.asarray(center_xy, dtype=np.float64)
    return on_terrain(r, [start, start + length_m * np.asarray(r) / grade], lift_m)


def intersect_ray(
    r: FloatArray, origin: npt.ArrayLike, direction: npt.ArrayLike
) -> FloatArray | None:
    """Where a pointer ray meets the terrain plane, or None if it misses.

    The plane is ``n . p = 0`` with ``n = (-r_x, -r_y, 1)``; the ray
    ``p = o + s d`` meets it at ``s = -(n . o) / (n . d)``, which must be
    positive (in front of the camera).
    """
    o = np.asarray(origin, dtype=np.float64)
    d = np.asarray(direction, dtype=np.float64)
    normal = np.array([-r[0], -r[1], 1.0])
    denominator = float(normal @ d)
    if abs(denominator) < 1e-12:
        return None
    s = -float(normal @ o) / denominator
    if s <= 0.0:
        return None
    return o + s * d


def grid_labels(
    center_xy: npt.ArrayLike,
    half_size_m: float,
    r: FloatArray,
    spacing_m: float = 20.0,
    lift_m: float = 0.3,
) -> list[tuple[str, FloatArray]]:
    """Labels of the grid lines every ``spacing_m``: eastings along the south edge
    (``E 20``), northings along the west edge (``N -40``), in site-frame metres."""
    cx, cy = np.asarray(center_xy, dtype=np.float64)
    labels = []
    for s in np.arange(
        math.ceil((cx - half_size_m) / spacing_m) * spacing_m, cx + half_size_m + 1e-9, spacing_m
    ):
        labels.append((f"E {s:.0f}", on_terrain(r, (s, cy - half_size_m + 2.0), lift_m)))
    for s in np.arange(
        math.ceil((cy - half_size_m) / spacing_m) * spacing_m, cy + half_size_m + 1e-9, spacing_m
    ):
        labels.append((f"N {s:.0f}", on_terrain(r, (cx - half_size_m + 2.0, s), lift_m)))
    return labels


CONTOUR_INTERVALS_M = (0.5, 1.0, 2.0, 5.0, 10.0, 20.0)
MIN_CONTOUR_SPACING_M = 6.0
"""Contours closer than this on the ground would blur into the 10 m grid."""


def contour_interval(grade_percent: float) -> float | None:
    """The smallest round height step whose contours lie at least
    :data:`MIN_CONTOUR_SPACING_M` apart on the ground; None on level ground."""
    grade = grade_percent / 100.0
    if grade < 1e-6:
        return None
    for interval in CONTOUR_INTERVALS_M:
        if interval / grade >= MIN_CONTOUR_SPACING_M:
            return interval
    return CONTOUR_INTERVALS_M[-1]


def contour_lines(
    r: FloatArray,
    center_xy: npt.ArrayLike,
    half_size_m: float,
    interval_m: float,
    lift_m: float = 0.08,
) -> list[tuple[float, FloatArray]]:
    """Lines of equal height ``z = k * interval_m`` across the square patch, each as its
    height and its two (3,) end points on the terrain: the plane's contours are straight,
    square to the gradient r."""
    grade = float(np.linalg.norm(r))
    center = np.asarray(center_xy, dtype=np.float64)
    uphill, across = np.asarray(r) / grade, np.array([-r[1], r[0]]) / grade
    corners = center + half_size_m * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]])
    heights = corners @ np.asarray(r)
    lines = []
    for k in range(
        math.ceil(heights.min() / interval_m), math.floor(heights.max() / interval_m) + 1
    ):
        z = k * interval_m
        foot = uphill * z / grade  # The point of the contour nearest the site origin.
        ends = _clip_to_square(foot, across, center, half_size_m)
        if ends is not None:
            lines.append((z, on_terrain(r, ends, lift_m)))
    return lines


def _clip_to_square(
    point: FloatArray, direction: FloatArray, center: FloatArray, half: float
) -> FloatArray | None:
    """The (2, 2) end points of the line ``point + s direction`` inside the square."""
    low, high = -np.inf, np.inf
    for axis in (0, 1):
        if abs(direction[axis]) < 1e-12:
            if abs(point[axis] - center[axis]) > half:
                return None
            continue
        a = (center[axis] - half - point[axis]) / direction[axis]
        b = (center[axis] + half - point[axis]) / direction[axis]
        low, high = max(low, min(a, b)), min(high, max(a, b))
    if high - low < 1e-6:
        return None
    return np.array([point + low * direction, point + high * direction])
