"""Synthetic GeoTIFF DEMs written with rasterio: analytic sites about a target, in any CRS.

A site is a height function of ENU metres about the target (``east, north ->
metres above the target's ground``) on top of a base height. :func:`site_tiff`
samples it at the pixel centres of a raster in UTM or in WGS84 geographic
coordinates, going from each centre to ENU with pyproj's topocentric
conversion (not the pymap3d the planner uses), so the same site written in
two CRSs is two independent rasters of one surface.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pyproj
import rasterio
from rasterio.io import MemoryFile
from rasterio.transform import from_origin

LAT0, LON0 = 49.2, 16.6  # Brno: UTM zone 33N.
UTM = "EPSG:32633"
BASE_M = 300.0
"""The target's ground above the datum, m."""

Site = Callable[[np.ndarray, np.ndarray], np.ndarray]


def flat(east, north):
    return np.zeros_like(np.asarray(east, dtype=float) + np.asarray(north, dtype=float))


def ridge(east, north):
    """A ridge 12 m high across a northbound approach, 22 m south of the target."""
    return 12.0 * np.exp(-(((np.asarray(north) + 22.0) / 10.0) ** 2)) + 0 * np.asarray(east)


def valley(east, north):
    """A valley along north-south through the target, 8 m deep at 40 m east and west."""
    return 8.0 * (1.0 - np.exp(-((np.asarray(east) / 25.0) ** 2))) + 0 * np.asarray(north)


def cliff(east, north):
    """A cliff 15 m high 25 m north of (behind a northbound drop on) the target: 43 degrees
    at its steepest."""
    return 15.0 / (1.0 + np.exp(-(np.asarray(north) - 25.0) / 4.0)) + 0 * np.asarray(east)


def slope(east, north, grade=0.2, uphill_deg=30.0):
    """The plane of ``planner.model``: ``z = r . (x, y)``."""
    b = math.radians(uphill_deg)
    return grade * (math.sin(b) * np.asarray(east) + math.cos(b) * np.asarray(north))


def topocentric(lat0: float = LAT0, lon0: float = LON0, h0: float = 0.0) -> pyproj.Transformer:
    """WGS84 (lon, lat, h) -> ENU metres about (lat0, lon0, h0), by PROJ."""
    return pyproj.Transformer.from_pipeline(
        "+proj=pipeline +step +proj=cart +ellps=WGS84 "
        f"+step +proj=topocentric +ellps=WGS84 +lat_0={lat0} +lon_0={lon0} +h_0={h0}"
    )


def _centres_lonlat(crs: str, transform, width: int, height: int):
    cols, rows = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    t = transform
    x, y = t.a * cols + t.b * rows + t.c, t.d * cols + t.e * rows + t.f
    if crs == "EPSG:4326":
        return x, y
    to_wgs84 = pyproj.Transformer.from_crs(crs, "EPSG:4326", always_xy=True)
    return to_wgs84.transform(x, y)


def raster_of(site: Site, crs: str, half_m: float, step_m: float, base_m: float = BASE_M):
    """(heights, transform) of ``site`` on a north-up raster about the target in ``crs``."""
    if crs == "EPSG:4326":
        dlat = step_m / 111_250.0
        dlon = dlat / math.cos(math.radians(LAT0))
        n = int(2 * half_m / step_m)
        transform = from_origin(LON0 - n / 2 * dlon, LAT0 + n / 2 * dlat, dlon, dlat)
    else:
        x0, y0 = pyproj.Transformer.from_crs("EPSG:4326", crs, always_xy=True).transform(LON0, LAT0)
        n = int(2 * half_m / step_m)
        # Off the target by a third of a pixel, so no pixel centre sits on it.
        transform = from_origin(x0 - half_m + step_m / 3, y0 + half_m - step_m / 3, step_m, step_m)
    lon, lat = _centres_lonlat(crs, transform, n, n)
    # The ENU position of each pixel's ground point; the height's effect on east and north
    # is millimetres, so the ground point is taken on the ellipsoid at the target's height.
    east, north, _ = topocentric().transform(lon, lat, np.zeros_like(lon))
    return base_m + site(east, north), transform


def tiff_bytes(
    heights: np.ndarray,
    transform,
    crs: str | None,
    nodata: float | None = None,
    bands: int = 1,
    dtype: str = "float32",
) -> bytes:
    """A GeoTIFF of ``heights`` (rows x columns) in memory."""
    profile = {
        "driver": "GTiff",
        "width": heights.shape[1],
        "height": heights.shape[0],
        "count": bands,
        "dtype": dtype,
        "transform": transform,
    }
    if crs is not None:
        profile["crs"] = crs
    if nodata is not None:
        profile["nodata"] = nodata
    with MemoryFile() as memory:
        with memory.open(**profile) as dataset:
            for band in range(1, bands + 1):
                dataset.write(heights.astype(dtype), band)
        return bytes(memory.read())


def site_tiff(
    site: Site, crs: str = UTM, half_m: float = 300.0, step_m: float = 5.0, **kwargs
) -> bytes:
    """``site`` as a GeoTIFF in ``crs`` covering ``half_m`` about the target."""
    heights, transform = raster_of(site, crs, half_m, step_m)
    return tiff_bytes(heights, transform, crs, **kwargs)


assert rasterio.__version__  # The helper needs rasterio; say so at import, not at first use.
