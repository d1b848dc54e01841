"""Obstacles and keep-out zones as meshes: prisms, wires with their radius, no-fly walls.

Input is the planner's geometry in ENU about the target (``planner.airspace.obstacles``:
a prism's polygon and top above the target's ground, a wire's 3D polyline and radius, a
no-fly polygon), taken here as plain rings and arrays. A prism stands from below the
lowest ground under it (``base_m``) to its top: walls and a triangulated top cap. A wire
is a tube of its clearance radius. A no-fly zone is a translucent wall from below the
ground to ``ceiling_m``, open at the top, so the path is seen crossing it.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from viewer.geometry.site.ground import FloatArray

IntArray = npt.NDArray[np.int64]


def _open_ring(ring: npt.ArrayLike) -> FloatArray:
    """The ring's (N, 2) vertices without the closing repeat, counter-clockwise."""
    xy = np.asarray(ring, dtype=np.float64)[:, :2]
    if np.allclose(xy[0], xy[-1]):
        xy = xy[:-1]
    area = 0.5 * np.sum(xy[:, 0] * np.roll(xy[:, 1], -1) - np.roll(xy[:, 0], -1) * xy[:, 1])
    return xy if area > 0 else xy[::-1]


def walls(ring: npt.ArrayLike, bottom_m: float, top_m: float) -> tuple[FloatArray, IntArray]:
    """Vertical walls around a polygon's ring from ``bottom_m`` to ``top_m``, outward faces
    counter-clockwise seen from outside."""
    xy = _open_ring(ring)
    n = len(xy)
    low = np.column_stack([xy, np.full(n, bottom_m)])
    high = np.column_stack([xy, np.full(n, top_m)])
    vertices = np.concatenate([low, high])
    k = np.arange(n)
    k1 = (k + 1) % n
    faces = np.concatenate([np.stack([k, k1, n + k1], -1), np.stack([k, n + k1, n + k], -1)])
    return vertices, faces.astype(np.int64)


def cap(ring: npt.ArrayLike, height_m: float) -> tuple[FloatArray, IntArray]:
    """A polygon's face at ``height_m``, triangulated (constrained Delaunay, so a concave
    outline keeps its notches), facing up."""
    import shapely

    xy = _open_ring(ring)
    polygon = shapely.Polygon(xy)
    triangles = shapely.get_parts(shapely.constrained_delaunay_triangles(polygon))
    corners = np.array([np.asarray(t.exterior.coords)[:3] for t in triangles])  # (T, 3, 2)
    edge1, edge2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    clockwise = edge1[:, 0] * edge2[:, 1] - edge1[:, 1] * edge2[:, 0] < 0
    corners[clockwise] = corners[clockwise][:, ::-1]
    vertices = np.column_stack([corners.reshape(-1, 2), np.full(len(corners) * 3, height_m)])
    return vertices, np.arange(len(vertices), dtype=np.int64).reshape(-1, 3)


def prism(ring: npt.ArrayLike, base_m: float, top_m: float) -> tuple[FloatArray, IntArray]:
    """A closed-topped prism: :func:`walls` and the top :func:`cap`."""
    wv, wf = walls(ring, base_m, top_m)
    cv, cf = cap(ring, top_m)
    return np.concatenate([wv, cv]), np.concatenate([wf, cf + len(wv)])


def tube(points_m: npt.ArrayLike, radius_m: float, sides: int = 8) -> tuple[FloatArray, IntArray]:
    """A tube of ``radius_m`` around a 3D polyline (N, 3): a ring of ``sides`` vertices at
    each point, square to the segment's direction (the mean of both at a joint)."""
    p = np.asarray(points_m, dtype=np.float64)
    tangents = np.gradient(p, axis=0)
    tangents /= np.linalg.norm(tangents, axis=1, keepdims=True)
    up = np.where(np.abs(tangents[:, 2:3]) > 0.9, [[1.0, 0.0, 0.0]], [[0.0, 0.0, 1.0]])
    u = np.cross(tangents, up)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    v = np.cross(tangents, u)
    angles = np.linspace(0.0, 2.0 * math.pi, sides, endpoint=False)
    ring = np.cos(angles)[None, :, None] * u[:, None] + np.sin(angles)[None, :, None] * v[:, None]
    vertices = (p[:, None] + radius_m * ring).reshape(-1, 3)
    i, k = np.meshgrid(np.arange(len(p) - 1), np.arange(sides), indexing="ij")
    a = i * sides + k
    b = i * sides + (k + 1) % sides
    faces = np.concatenate(
        [
            np.stack([a, b, b + sides], -1).reshape(-1, 3),
            np.stack([a, b + sides, a + sides], -1).reshape(-1, 3),
        ]
    )
    return vertices, faces.astype(np.int64)
