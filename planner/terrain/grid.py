"""A local ENU grid about the target: the DEM cropped and resampled where the manoeuvre flies.

:func:`local_grid` samples a :class:`~planner.terrain.surface.Surface` on a
regular east-north grid over an :class:`Extent` (metres about the target),
at the DEM's own resolution unless told otherwise, and refuses a DEM that
does not cover the extent (how far it must reach, in which directions, and
how far it does) or that has no data under it (where). Heights are metres
above the target's ground; :attr:`LocalGrid.target_height` is that ground in
the DEM's datum. :func:`manoeuvre_extent` is the extent a dive needs: the
start's distance behind the target, the recovery beyond it, and a margin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.terrain.coordinates import AbsoluteHeight, Origin, bearing_distance, geodetic_of
from planner.terrain.dem import bilinear_pixels
from planner.terrain.errors import CoverageError
from planner.terrain.surface import Surface

MAX_GRID_NODES = 1_000_000
"""At most this many grid nodes (1000 x 1000): a coarser spacing or a smaller extent."""
METRES_PER_DEGREE = 111_320.0
"""A degree of latitude (and of longitude at the equator), for a geographic DEM's pixel."""


@dataclass(frozen=True)
class Extent:
    """A rectangle of ENU metres about the target: east and north bounds."""

    east_min_m: float
    east_max_m: float
    north_min_m: float
    north_max_m: float

    @classmethod
    def around(cls, radius_m: float) -> Extent:
        return cls(-radius_m, radius_m, -radius_m, radius_m)


@dataclass(frozen=True)
class LocalGrid:
    """Heights (m above the target's ground) on a regular ENU grid, ``heights_m[i, j]`` at
    ``(east_m[i], north_m[j])``."""

    east_m: np.ndarray
    north_m: np.ndarray
    heights_m: np.ndarray
    spacing_m: float
    origin: Origin
    target_height: AbsoluteHeight

    def height_m(self, east, north) -> np.ndarray:
        """Bilinear on the grid (NaN off it): the grid's own surface, for checks."""
        col = (np.asarray(north, float) - self.north_m[0]) / self.spacing_m
        row = (np.asarray(east, float) - self.east_m[0]) / self.spacing_m
        return bilinear_pixels(self.heights_m, row, col)


def manoeuvre_extent(
    distance_m: float,
    beyond_m: float,
    heading_deg: float | None = None,
    margin_m: float = 20.0,
) -> Extent:
    """What a dive covers: from ``distance_m`` behind the target to ``beyond_m`` past it,
    along ``heading_deg`` (a corridor ``margin_m`` wide each side), or along any heading
    (None: a square about the circle of the longer of the two), plus ``margin_m``."""
    if heading_deg is None:
        return Extent.around(max(distance_m, beyond_m) + margin_m)
    psi = math.radians(heading_deg)
    sx, sy = math.sin(psi), math.cos(psi)
    east = (-distance_m * sx, beyond_m * sx)
    north = (-distance_m * sy, beyond_m * sy)
    return Extent(
        min(east) - margin_m, max(east) + margin_m, min(north) - margin_m, max(north) + margin_m
    )


def default_spacing_m(surface: Surface) -> float:
    """The DEM's finer pixel side in metres (degrees taken at the target's latitude)."""
    width, height = surface.dem.pixel_size
    if surface.dem.crs.is_geographic:
        scale = math.cos(math.radians(surface.origin.lat_deg))
        return min(width * METRES_PER_DEGREE * scale, height * METRES_PER_DEGREE)
    factor = surface.dem.crs.axis_info[0].unit_conversion_factor  # metres per CRS unit
    return min(width, height) * factor


def local_grid(surface: Surface, extent: Extent, spacing_m: float | None = None) -> LocalGrid:
    """``surface`` on a regular grid over ``extent``; raises :class:`CoverageError`."""
    step = spacing_m if spacing_m is not None else default_spacing_m(surface)
    nx = int(math.ceil((extent.east_max_m - extent.east_min_m) / step)) + 1
    ny = int(math.ceil((extent.north_max_m - extent.north_min_m) / step)) + 1
    if nx * ny > MAX_GRID_NODES:
        raise CoverageError(
            "spacing_m",
            f"a {step:g} m grid over {extent} has {nx} x {ny} nodes; the limit is "
            f"{MAX_GRID_NODES}: use a coarser spacing or a smaller extent",
            step,
            MAX_GRID_NODES,
        )
    east = extent.east_min_m + step * np.arange(nx)
    north = extent.north_min_m + step * np.arange(ny)
    e, n = np.meshgrid(east, north, indexing="ij")
    heights = surface.height_m(e, n)
    if not np.isfinite(heights).all():
        _refuse_gaps(surface, e, n, heights)
    return LocalGrid(east, north, heights, step, surface.origin, surface.target_height)


def _refuse_gaps(surface: Surface, east: np.ndarray, north: np.ndarray, heights) -> None:
    """Say why some grid nodes have no height: off the raster (how far it must reach), or
    a void in it (where)."""
    gaps = ~np.isfinite(heights)
    on = _on_raster(surface, east, north)
    if (gaps & ~on).any():
        short = _shortfalls(east, north, on)
        parts = [
            f"{need:.0f} m {d} of the target (it reaches {got:.0f} m)" for d, need, got in short
        ]
        raise CoverageError(
            "dem",
            "does not cover the manoeuvre: it must reach " + ", ".join(parts) + "; give a DEM "
            "that covers the whole approach and recovery",
            None,
            {d: round(need, 1) for d, need, _ in short},
        )
    i, j = np.argwhere(gaps)[0]
    bearing, distance = bearing_distance(float(east[i, j]), float(north[i, j]))
    raise CoverageError(
        "dem",
        f"has no data under the manoeuvre at {int(gaps.sum())} grid nodes, e.g. "
        f"{east[i, j]:.0f} m east, {north[i, j]:.0f} m north of the target ({distance:.0f} m "
        f"at {bearing:.0f} deg): fill the voids (gdal_fillnodata.py) or use another DEM",
        int(gaps.sum()),
        0,
    )


def _on_raster(surface: Surface, east: np.ndarray, north: np.ndarray) -> np.ndarray:
    """Whether each ENU point lies within the raster's pixel centres (data or not)."""
    import pyproj

    lat, lon, _ = geodetic_of(surface.origin, east, north, np.zeros_like(east))
    to_dem = pyproj.Transformer.from_crs("EPSG:4326", surface.dem.crs, always_xy=True)
    x, y = to_dem.transform(lon, lat)
    inverse = ~surface.dem.transform
    col = inverse.a * x + inverse.b * y + inverse.c - 0.5
    row = inverse.d * x + inverse.e * y + inverse.f - 0.5
    rows, cols = surface.dem.shape
    return (row >= 0) & (row <= rows - 1) & (col >= 0) & (col <= cols - 1)


def _shortfalls(east: np.ndarray, north: np.ndarray, on: np.ndarray) -> list[tuple]:
    """(direction, how far the grid needs, how far the raster reaches) where it falls short,
    along east, west, north and south of the target."""
    out = []
    for name, along in (("north", north), ("east", east), ("south", -north), ("west", -east)):
        need, got = float(along.max()), float(along[on].max()) if on.any() else 0.0
        if need > got + 1e-6:
            out.append((name, need, max(got, 0.0)))
    return out
