"""The ground as a triangle mesh, shaded as a relief map.

Hillshade (the cartographer's, e.g. Horn 1981 / ESRI's "Hillshade"): the cosine of the
angle between the ground's normal and the direction to the sun,
``shade = max(0, n . l)`` with ``n = (-dz/dx, -dz/dy, 1) / |.|`` from central
differences and ``l = (sin A cos h, cos A cos h, sin h)``, A the sun's compass azimuth
(315 deg: from the north-west, as maps are lit so that relief does not read inverted)
and h its altitude (45 deg). Level ground is ``sin h``; a face turned to the sun at
90 deg - h is 1; a face turned away steeper than h is 0.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from viewer.geometry.site.ground import FloatArray, Ground

SUN_AZIMUTH_DEG = 315.0
SUN_ALTITUDE_DEG = 45.0
GROUND_COLOR = (206, 198, 152)
"""The plane's dry grass (viewer.geometry.terrain), so a DEM reads as the same ground."""
AMBIENT = 0.35
"""The share of the colour a face in full shadow keeps: a shadowed valley stays readable."""


def mesh_of(ground: Ground) -> tuple[FloatArray, npt.NDArray[np.int64]]:
    """Vertices (V, 3) and faces (F, 3) of the grid, counter-clockwise seen from above;
    no face on a cell with a void corner."""
    nx, ny = ground.heights_m.shape
    e, n = np.meshgrid(ground.east_m, ground.north_m, indexing="ij")
    vertices = np.stack([e.ravel(), n.ravel(), ground.heights_m.ravel()], axis=-1)
    # Vertex (i, j) is east column i, north row j: index i * ny + j.
    i, j = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1), indexing="ij")
    sw = (i * ny + j).ravel()
    se, nw = sw + ny, sw + 1
    ne = se + 1
    faces = np.concatenate([np.stack([sw, se, ne], -1), np.stack([sw, ne, nw], -1)])
    finite = np.isfinite(vertices[:, 2])
    faces = faces[finite[faces].all(axis=1)]
    vertices = np.where(np.isfinite(vertices), vertices, 0.0)
    return vertices, faces.astype(np.int64)


def hillshade(
    ground: Ground,
    azimuth_deg: float = SUN_AZIMUTH_DEG,
    altitude_deg: float = SUN_ALTITUDE_DEG,
) -> FloatArray:
    """Shade in [0, 1] at every grid node (module docstring); NaN heights give NaN."""
    de, dn = ground.spacing_m
    dz_de, dz_dn = np.gradient(ground.heights_m, de, dn)
    norm = np.sqrt(dz_de**2 + dz_dn**2 + 1.0)
    a, h = math.radians(azimuth_deg), math.radians(altitude_deg)
    light = (math.sin(a) * math.cos(h), math.cos(a) * math.cos(h), math.sin(h))
    shade = (-dz_de * light[0] - dz_dn * light[1] + light[2]) / norm
    return np.clip(shade, 0.0, 1.0)


def vertex_colors(ground: Ground, base: tuple[int, int, int] = GROUND_COLOR) -> np.ndarray:
    """RGB (V, 3) uint8 per vertex, in :func:`mesh_of`'s order: ``base`` darkened by the
    hillshade down to :data:`AMBIENT` of it."""
    shade = np.nan_to_num(hillshade(ground), nan=1.0).ravel()
    factor = AMBIENT + (1.0 - AMBIENT) * shade
    return np.clip(factor[:, None] * np.asarray(base, float), 0, 255).astype(np.uint8)
