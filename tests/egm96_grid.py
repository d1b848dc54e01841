"""An independent reader of the EGM96 grid (``egm96_15.gtx``) the geoid module uses through PROJ.

GTX: a big-endian header (south latitude, west longitude, latitude and
longitude steps in degrees, rows, columns), then rows x columns float32
undulations, south row first. Bilinear interpolation, longitude wrapped.
"""

from __future__ import annotations

import math
from functools import cache
from pathlib import Path

import numpy as np

GRID = Path("/usr/share/proj/egm96_15.gtx")


@cache
def _grid() -> tuple[np.ndarray, np.ndarray]:
    header = np.fromfile(GRID, dtype=">f8", count=4)
    rows, cols = np.fromfile(GRID, dtype=">i4", count=2, offset=32)
    values = np.fromfile(GRID, dtype=">f4", offset=40).reshape(rows, cols).astype(float)
    return header, values


def undulation_m(lat_deg: float, lon_deg: float) -> float:
    """N = h - H at a point, from the grid file alone."""
    (lat0, lon0, dlat, dlon), values = _grid()
    rows, cols = values.shape
    y = (lat_deg - lat0) / dlat
    x = ((lon_deg - lon0) % 360.0) / dlon
    i, j = min(int(math.floor(y)), rows - 2), int(math.floor(x))
    fy, fx = y - i, x - j
    j1 = (j + 1) % cols
    j = j % cols
    return float(
        values[i, j] * (1 - fy) * (1 - fx)
        + values[i, j1] * (1 - fy) * fx
        + values[i + 1, j] * fy * (1 - fx)
        + values[i + 1, j1] * fy * fx
    )
