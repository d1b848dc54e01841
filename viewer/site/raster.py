"""A DEM's raster, read for drawing, and its ground in the ENU frame about a target.

The service checks a DEM (the planner's reader, the one validator); the viewer reads
the file it stored only to draw it: the first band's heights (no data as NaN), where
its pixels are and in which CRS. The ground about a target is what the planner's
``planner.terrain.surface`` gives: an ENU point's WGS84 position (pymap3d), that in the
DEM's CRS (pyproj), the raster bilinear between pixel centres, and that ground point's
ENU height, so the earth's curvature is kept. Heights are relative to the target's
ground, so the datum's geoid undulation (held over the site) cancels.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pymap3d

from viewer.geometry.site.graticule import GeoOrigin
from viewer.geometry.site.ground import FloatArray


class SiteInputError(ValueError):
    """A file the Site folder cannot use; the message says which and what to change."""


@dataclass(frozen=True)
class Raster:
    """Heights (rows x columns, NaN for no data), the pixel-corner transform, the CRS."""

    heights_m: FloatArray
    transform: Any  # affine.Affine: (column, row) of a pixel corner -> CRS x, y
    crs: Any  # pyproj.CRS, horizontal

    def bilinear(self, x: FloatArray, y: FloatArray) -> FloatArray:
        """Heights at CRS points, bilinear between pixel centres; NaN off them or by a void."""
        inverse = ~self.transform
        col = inverse.a * x + inverse.b * y + inverse.c - 0.5
        row = inverse.d * x + inverse.e * y + inverse.f - 0.5
        rows, cols = self.heights_m.shape
        inside = (row >= 0) & (row <= rows - 1) & (col >= 0) & (col <= cols - 1)
        r0 = np.clip(np.floor(np.where(inside, row, 0)).astype(int), 0, max(rows - 2, 0))
        c0 = np.clip(np.floor(np.where(inside, col, 0)).astype(int), 0, max(cols - 2, 0))
        s, t = np.where(inside, col - c0, 0.0), np.where(inside, row - r0, 0.0)
        h = self.heights_m
        r1, c1 = np.minimum(r0 + 1, rows - 1), np.minimum(c0 + 1, cols - 1)
        z = (h[r0, c0] * (1 - s) + h[r0, c1] * s) * (1 - t) + (
            h[r1, c0] * (1 - s) + h[r1, c1] * s
        ) * t
        return np.where(inside, z, np.nan)


def read_raster(content: bytes, name: str) -> Raster:
    """The first band of a GeoTIFF's bytes; SiteInputError when it is none."""
    import pyproj
    from rasterio.errors import RasterioIOError
    from rasterio.io import MemoryFile

    try:
        with MemoryFile(content) as memory, memory.open() as dataset:
            if dataset.crs is None:
                raise SiteInputError(
                    f"{name} has no CRS: export the DEM as a georeferenced GeoTIFF"
                )
            heights = np.ma.filled(dataset.read(1, masked=True).astype(np.float64), np.nan)
            transform, wkt = dataset.transform, dataset.crs.to_wkt()
    except RasterioIOError as exc:
        raise SiteInputError(f"{name} is not a readable GeoTIFF ({exc})") from None
    crs = pyproj.CRS.from_wkt(wkt)
    if crs.is_compound:  # the horizontal part; the vertical one is the service's business
        crs = crs.sub_crs_list[0]
    return Raster(heights, transform, crs)


def raster_centre(raster: Raster) -> tuple[float, float]:
    """WGS84 (lat, lon) of the pixel with data nearest the raster's middle."""
    import pyproj

    rows, cols = raster.heights_m.shape
    r, c = np.nonzero(np.isfinite(raster.heights_m))
    if r.size == 0:
        raise SiteInputError("the DEM has no pixel with data")
    k = int(np.argmin((r - rows / 2) ** 2 + (c - cols / 2) ** 2))
    x, y = raster.transform @ (c[k] + 0.5, r[k] + 0.5)
    lon, lat = pyproj.Transformer.from_crs(raster.crs, "EPSG:4326", always_xy=True).transform(x, y)
    return float(lat), float(lon)


@dataclass(frozen=True)
class RasterGround:
    """The raster about a target: ENU heights above the target's ground."""

    raster: Raster
    origin: GeoOrigin

    def raw_m(self, lat: FloatArray, lon: FloatArray) -> FloatArray:
        import pyproj

        # A transformer per call: pyproj's are not to be shared between threads.
        to_crs = pyproj.Transformer.from_crs("EPSG:4326", self.raster.crs, always_xy=True)
        x, y = to_crs.transform(np.asarray(lon, float), np.asarray(lat, float))
        return self.raster.bilinear(np.asarray(x), np.asarray(y))

    def height_m(self, east: Any, north: Any) -> FloatArray:
        """The ground's ENU height under ENU points (NaN off the DEM)."""
        o = self.origin
        e, n = np.asarray(east, dtype=float), np.asarray(north, dtype=float)
        lat, lon, _ = pymap3d.enu2geodetic(
            e, n, np.zeros_like(e), o.lat_deg, o.lon_deg, o.h_ellipsoid_m
        )
        raw = self.raw_m(lat, lon)
        _, _, up = pymap3d.geodetic2enu(lat, lon, raw, o.lat_deg, o.lon_deg, o.h_ellipsoid_m)
        return np.asarray(up, dtype=float)


def ground_about(raster: Raster, lat_deg: float, lon_deg: float) -> RasterGround:
    """The raster about a target at WGS84 (lat, lon), whose ground the raster gives (its
    height is taken as ellipsoidal: relative heights do not depend on the datum)."""
    probe = RasterGround(raster, GeoOrigin(lat_deg, lon_deg, 0.0))
    height = float(probe.raw_m(np.array(lat_deg), np.array(lon_deg)))
    if not np.isfinite(height):
        raise SiteInputError(
            f"the DEM has no height at lat {lat_deg:.6f}, lon {lon_deg:.6f} (off the raster or "
            "in a void): pick the target on the DEM"
        )
    return RasterGround(raster, GeoOrigin(lat_deg, lon_deg, height))
