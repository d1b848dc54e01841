"""Reading a DEM: a one-band GeoTIFF in any CRS PROJ knows, checked, with its heights' datum.

:func:`read_dem` takes a path or the file's bytes and returns a :class:`Dem`
(:func:`describe_dem` says what it is, as the service lists it):
the heights as float64 (NaN where the file has no data), the affine map from
pixel to CRS coordinates, the CRS as WKT and the vertical datum of the
heights. Copernicus GLO-30 tiles carry EPSG:4326 and heights above the
EGM2008 geoid, SRTM tiles EPSG:4326 and EGM96: neither says so in the file,
so the caller declares the datum (``vertical_datum``) unless the CRS is a
compound one with a vertical part (e.g. EPSG:32633+5773), which then wins.

Every refusal is a :class:`~planner.terrain.errors.DemError` naming what is
wrong, the limit and what to change: not a TIFF, unreadable, not one band,
no CRS or one PROJ does not know, a rotated raster, too many pixels or bytes,
no data at all, heights outside any plausible range (with where). Voids
(nodata) are kept as NaN: a tile may have them far from the site, and the
local grid refuses only those under the manoeuvre.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from planner.terrain.errors import DemError

VerticalDatum = Literal["ellipsoid", "egm96", "egm2008"]
"""What a DEM's heights are measured from: the WGS84 ellipsoid or a geoid (mean sea level)."""
VERTICAL_DATUMS: tuple[VerticalDatum, ...] = ("ellipsoid", "egm96", "egm2008")
GEOID_MODELS = {"egm96": "EGM96", "egm2008": "EGM2008"}
"""The geoid model (:mod:`planner.terrain.geoid`) of each gravity-related datum."""

MAX_PIXELS = 16_000_000
"""At most this many pixels: a 1 x 1 degree GLO-30 tile (3600 x 3600) fits, a site needs less."""
MAX_BYTES = 128 * 2**20
"""At most this many bytes of file."""
MIN_HEIGHT_M = -500.0
MAX_HEIGHT_M = 9000.0
"""Plausible heights, m: the Dead Sea shore (-430 m) to Everest (8849 m), geoid or ellipsoid."""

_TIFF_MAGIC = (b"II*\x00", b"MM\x00*", b"II+\x00", b"MM\x00+")  # TIFF and BigTIFF, both orders.


@dataclass(frozen=True)
class Dem:
    """A checked DEM: heights (rows x columns, NaN for no data) and where they are.

    ``transform`` maps (column, row) of a pixel's corner to CRS coordinates
    (GDAL's convention: pixel centres at half-integers); ``crs_wkt`` is the
    horizontal CRS (a compound CRS's vertical part is in ``vertical_datum``).
    """

    heights_m: np.ndarray
    transform: Any  # affine.Affine
    crs_wkt: str
    vertical_datum: VerticalDatum
    name: str = "dem"

    @property
    def shape(self) -> tuple[int, int]:
        rows, cols = self.heights_m.shape
        return (rows, cols)

    @property
    def pixel_size(self) -> tuple[float, float]:
        """The pixel's width and height in CRS units (degrees for a geographic CRS)."""
        return (abs(float(self.transform.a)), abs(float(self.transform.e)))

    @property
    def crs(self) -> Any:
        """The horizontal CRS as a ``pyproj.CRS``."""
        import pyproj

        return pyproj.CRS.from_wkt(self.crs_wkt)

    def bilinear(self, x: Any, y: Any) -> np.ndarray:
        """Heights at CRS coordinates (x, y), bilinear between pixel centres, vectorised.

        NaN outside the centres' hull and wherever one of the four pixels has no data.
        """
        inverse = ~self.transform
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        col = inverse.a * x + inverse.b * y + inverse.c - 0.5
        row = inverse.d * x + inverse.e * y + inverse.f - 0.5
        return bilinear_pixels(self.heights_m, row, col)


def bilinear_pixels(heights: np.ndarray, row: np.ndarray, col: np.ndarray) -> np.ndarray:
    """Bilinear interpolation of ``heights`` at fractional (row, col) of pixel centres."""
    rows, cols = heights.shape
    inside = (row >= 0.0) & (row <= rows - 1) & (col >= 0.0) & (col <= cols - 1)
    r = np.where(inside, row, 0.0)
    c = np.where(inside, col, 0.0)
    # The last centre belongs to the cell before it, so every index pair exists.
    r0 = np.minimum(np.floor(r).astype(np.intp), max(rows - 2, 0))
    c0 = np.minimum(np.floor(c).astype(np.intp), max(cols - 2, 0))
    r1 = np.minimum(r0 + 1, rows - 1)
    c1 = np.minimum(c0 + 1, cols - 1)
    fr, fc = r - r0, c - c0
    value = (
        heights[r0, c0] * (1 - fr) * (1 - fc)
        + heights[r0, c1] * (1 - fr) * fc
        + heights[r1, c0] * fr * (1 - fc)
        + heights[r1, c1] * fr * fc
    )
    return np.where(inside, value, np.nan)


def read_dem(
    source: str | Path | bytes,
    vertical_datum: VerticalDatum | None = None,
    max_pixels: int = MAX_PIXELS,
    max_bytes: int = MAX_BYTES,
) -> Dem:
    """Read and check a GeoTIFF DEM from a path or its bytes; raises :class:`DemError`."""
    data = Path(source).read_bytes() if isinstance(source, str | Path) else bytes(source)
    name = Path(source).name if isinstance(source, str | Path) else "dem"
    _check_bytes(data, max_bytes)
    from rasterio.errors import RasterioIOError
    from rasterio.io import MemoryFile

    try:
        with MemoryFile(data) as memory, memory.open() as dataset:
            _check_dataset(dataset, max_pixels)
            crs_wkt, declared = _horizontal_crs(dataset.crs.to_wkt())
            band = dataset.read(1, masked=True).astype(np.float64)
            transform = dataset.transform
    except RasterioIOError as exc:
        raise DemError(
            "dem", f"is not a readable GeoTIFF ({exc}); export the DEM as a GeoTIFF"
        ) from None
    heights = np.ma.filled(band, np.nan)
    datum = _datum(declared, vertical_datum)
    dem = Dem(heights, transform, crs_wkt, datum, name)
    _check_heights(dem)
    return dem


def describe_dem(dem: Dem) -> dict[str, Any]:
    """What ``dem`` is, valid as ``schemas.DemSummary``: its CRS, its bounds in that CRS and
    on WGS84 (the box of its densified edges), pixel size, size, vertical datum, the range
    of its heights and how many pixels have no data."""
    import pyproj

    crs = dem.crs
    rows, cols = dem.shape
    t = dem.transform
    xs = (float(t.c), float(t.c + t.a * cols))
    ys = (float(t.f), float(t.f + t.e * rows))
    left, right, bottom, top = min(xs), max(xs), min(ys), max(ys)
    to_wgs84 = pyproj.Transformer.from_crs(crs, "EPSG:4326", always_xy=True)
    west, south, east, north = to_wgs84.transform_bounds(left, bottom, right, top, densify_pts=21)
    width, height = dem.pixel_size
    voids = int(np.count_nonzero(~np.isfinite(dem.heights_m)))
    return {
        "crs": {
            "name": crs.name,
            "epsg": crs.to_epsg(),
            "unit": crs.axis_info[0].unit_name if crs.axis_info else "unknown",
            "wkt": dem.crs_wkt,
        },
        "bounds": {"left": left, "bottom": bottom, "right": right, "top": top},
        "bounds_wgs84": {
            "west_deg": west,
            "south_deg": south,
            "east_deg": east,
            "north_deg": north,
        },
        "resolution": {"x": width, "y": height},
        "size": {"width": cols, "height": rows},
        "vertical_datum": dem.vertical_datum,
        "height_range": {
            "min_m": float(np.nanmin(dem.heights_m)),
            "max_m": float(np.nanmax(dem.heights_m)),
        },
        "voids": voids,
    }


def _check_bytes(data: bytes, max_bytes: int) -> None:
    if len(data) > max_bytes:
        raise DemError(
            "dem",
            f"is {len(data)} bytes ({len(data) / 2**20:.1f} MiB); the limit is {max_bytes} "
            f"bytes ({max_bytes / 2**20:.1f} MiB): crop it to the site (a few kilometres "
            "about the target are plenty)",
            len(data),
            max_bytes,
        )
    if data[:4] not in _TIFF_MAGIC:
        raise DemError(
            "dem",
            f"is not a TIFF (it starts with {data[:4]!r}, a TIFF with b'II*\\x00' or "
            "b'MM\\x00*'); export the DEM as a GeoTIFF",
        )


def _check_dataset(dataset: Any, max_pixels: int) -> None:
    if dataset.driver != "GTiff":
        raise DemError("dem", f"is read as {dataset.driver}, not as a GeoTIFF; export a GeoTIFF")
    if dataset.count != 1:
        raise DemError(
            "dem",
            f"has {dataset.count} bands; a DEM has one band of heights: keep the height band "
            "(gdal_translate -b 1)",
            dataset.count,
            1,
        )
    pixels = dataset.width * dataset.height
    if pixels > max_pixels:
        raise DemError(
            "dem",
            f"has {dataset.width} x {dataset.height} = {pixels} pixels; the limit is "
            f"{max_pixels}: crop it to the site or coarsen it",
            pixels,
            max_pixels,
        )
    if dataset.crs is None:
        raise DemError(
            "dem",
            "has no CRS (no GeoTIFF keys): give it the CRS it was made in "
            "(gdal_edit.py -a_srs EPSG:...)",
        )
    t = dataset.transform
    if t.b != 0.0 or t.d != 0.0:
        raise DemError(
            "dem", "is a rotated raster; warp it north-up first (gdalwarp)", [t.b, t.d], 0.0
        )
    dtype = np.dtype(dataset.dtypes[0])
    # Complex numbers are numbers to numpy, but no height is one.
    if not np.issubdtype(dtype, np.number) or np.issubdtype(dtype, np.complexfloating):
        raise DemError(
            "dem",
            f"holds {dataset.dtypes[0]} values, not heights: export the height band as "
            "integers or floats (gdal_translate -ot Float32)",
        )
    _check_pixels(t, dataset.width, dataset.height, dataset.crs)


def _check_pixels(t: Any, width: int, height: int, crs: Any) -> None:
    """A pixel of some size, a finite transform, and a geographic raster on the globe."""
    if not all(math.isfinite(float(v)) for v in (t.a, t.c, t.e, t.f)):
        raise DemError("dem", "has a geotransform that is not finite; georeference it again")
    if t.a == 0.0 or t.e == 0.0:
        raise DemError(
            "dem",
            f"has a pixel of size {abs(t.a):g} x {abs(t.e):g}: a pixel must have a width and "
            "a height; georeference it again (gdal_edit.py -a_ullr)",
            [abs(t.a), abs(t.e)],
            0.0,
        )
    if not crs.is_geographic:
        return
    lons = sorted((float(t.c), float(t.c + t.a * width)))
    lats = sorted((float(t.f), float(t.f + t.e * height)))
    if lats[0] < -90.0 or lats[1] > 90.0 or lons[0] < -180.0 or lons[1] > 360.0:
        raise DemError(
            "dem",
            f"reaches latitudes {lats[0]:g} to {lats[1]:g} and longitudes {lons[0]:g} to "
            f"{lons[1]:g} degrees; a geographic raster lies within -90 to 90 degrees of "
            "latitude and -180 to 360 of longitude: check its geotransform (degrees, not metres?)",
            [lats[0], lats[1]],
            [-90.0, 90.0],
        )


def _horizontal_crs(wkt: str) -> tuple[str, VerticalDatum | None]:
    """The horizontal CRS of the file's CRS and the datum its vertical part names, if any."""
    import pyproj

    try:
        crs = pyproj.CRS.from_wkt(wkt)
    except pyproj.exceptions.CRSError as exc:
        raise DemError("dem", f"has a CRS PROJ does not know ({exc}); reproject it") from None
    if crs.type_name == "Geographic 3D CRS":
        return crs.to_wkt(), "ellipsoid"
    if not crs.is_compound:
        return crs.to_wkt(), None
    horizontal, *vertical = crs.sub_crs_list
    names = " ".join(v.name for v in vertical).upper()
    said: VerticalDatum | None = None
    if "EGM2008" in names:
        said = "egm2008"
    elif "EGM96" in names:
        said = "egm96"
    else:
        raise DemError(
            "dem",
            f"has heights in {names.strip() or 'an unknown vertical CRS'}; firedrop reads "
            "the WGS84 ellipsoid, EGM96 or EGM2008: convert the heights to one of them",
        )
    return horizontal.to_wkt(), said


def _datum(said: VerticalDatum | None, declared: VerticalDatum | None) -> VerticalDatum:
    if declared is not None and declared not in VERTICAL_DATUMS:
        raise DemError(
            "vertical_datum",
            f"must be one of {', '.join(VERTICAL_DATUMS)}",
            declared,
            list(VERTICAL_DATUMS),
        )
    if said is not None and declared is not None and said != declared:
        raise DemError(
            "vertical_datum",
            f"is declared {declared}, but the DEM's CRS says {said}: drop the declaration",
            declared,
            said,
        )
    datum = said or declared
    if datum is None:
        raise DemError(
            "vertical_datum",
            "the DEM does not say what its heights are measured from: declare it (egm2008 "
            "for Copernicus GLO-30, egm96 for SRTM, ellipsoid for heights above WGS84)",
            None,
            list(VERTICAL_DATUMS),
        )
    return datum


def _check_heights(dem: Dem) -> None:
    heights = dem.heights_m
    valid = np.isfinite(heights)
    if not valid.any():
        raise DemError("dem", "has no data: every pixel is nodata", dem.shape, None)
    for worst, bound, limit in (
        (np.nanmax, np.greater, MAX_HEIGHT_M),
        (np.nanmin, np.less, MIN_HEIGHT_M),
    ):
        value = float(worst(heights))
        if bound(value, limit):
            row, col = np.argwhere(heights == value)[0]
            raise DemError(
                "dem",
                f"has a height of {value:g} m at {_where(dem, int(row), int(col))}; heights "
                f"must lie within {MIN_HEIGHT_M:g} to {MAX_HEIGHT_M:g} m: mark such pixels "
                "as nodata, or check the units (feet? decimetres?)",
                value,
                limit,
            )


def _where(dem: Dem, row: int, col: int) -> str:
    """A pixel in words: row and column, and its centre in the DEM's CRS and in WGS84."""
    t = dem.transform
    x = t.a * (col + 0.5) + t.b * (row + 0.5) + t.c
    y = t.d * (col + 0.5) + t.e * (row + 0.5) + t.f
    try:
        import pyproj

        to_wgs84 = pyproj.Transformer.from_crs(dem.crs, "EPSG:4326", always_xy=True)
        lon, lat = to_wgs84.transform(x, y)
        if math.isfinite(lat) and math.isfinite(lon):
            return f"row {row}, column {col} (lat {lat:.6f}, lon {lon:.6f})"
    except Exception:  # A where is a courtesy: it must never hide the real error.
        pass
    return f"row {row}, column {col} (x {x:.2f}, y {y:.2f} in the DEM's CRS)"
