"""A DEM as the service keeps it: what ``POST /v1/terrains`` answers, and pages of them.

``DemSummary`` is what the DEM is (``planner.terrain.dem.describe_dem`` gives it);
``TerrainInfo`` adds what the service knows of the upload (id, time, name, size).
"""

from datetime import datetime
from typing import Literal

from pydantic import Field

from schemas.core.base import Output


class DemCrs(Output):
    """The DEM's horizontal coordinate reference system."""

    name: str = Field(description="PROJ's name of the CRS, e.g. 'WGS 84 / UTM zone 33N'")
    epsg: int | None = Field(description="Its EPSG code, when it has one")
    unit: str = Field(description="Unit of its coordinates: metre, degree, ...")
    wkt: str = Field(description="The CRS as WKT2")


class NativeBounds(Output):
    """The raster's outer edges in its own CRS (the unit of ``crs.unit``)."""

    left: float = Field(description="Western edge, CRS x")
    bottom: float = Field(description="Southern edge, CRS y")
    right: float = Field(description="Eastern edge, CRS x")
    top: float = Field(description="Northern edge, CRS y")


class GeodeticBounds(Output):
    """The raster's outer edges on WGS84: the box that holds it (edges densified)."""

    west_deg: float = Field(description="Westernmost longitude, degrees east")
    south_deg: float = Field(description="Southernmost latitude, degrees north")
    east_deg: float = Field(description="Easternmost longitude, degrees east")
    north_deg: float = Field(description="Northernmost latitude, degrees north")


class PixelSize(Output):
    """A pixel's width and height in the unit of ``crs.unit``."""

    x: float = Field(description="Width of a pixel, CRS units")
    y: float = Field(description="Height of a pixel, CRS units")


class RasterSize(Output):
    width: int = Field(description="Columns of pixels")
    height: int = Field(description="Rows of pixels")


class HeightRange(Output):
    """The lowest and highest height of the DEM's pixels with data, in its vertical datum."""

    min_m: float = Field(description="Lowest height, m")
    max_m: float = Field(description="Highest height, m")


class DemSummary(Output):
    """What a DEM is: where it lies, how fine it is, what its heights are measured from."""

    crs: DemCrs = Field(description="The horizontal CRS")
    bounds: NativeBounds = Field(description="Outer edges in the CRS")
    bounds_wgs84: GeodeticBounds = Field(description="Outer edges on WGS84")
    resolution: PixelSize = Field(description="Pixel size in CRS units")
    size: RasterSize = Field(description="Pixels across and down")
    vertical_datum: Literal["ellipsoid", "egm96", "egm2008"] = Field(
        description="What the heights are measured from: the WGS84 ellipsoid, or mean sea "
        "level by the EGM96 or EGM2008 geoid"
    )
    height_range: HeightRange = Field(description="Heights of the pixels with data")
    voids: int = Field(
        description="Pixels without data (nodata): kept, and refused only where a plan "
        "needs the ground"
    )


class TerrainInfo(DemSummary):
    """A stored DEM: the answer to ``POST /v1/terrains`` and ``GET /v1/terrains/{id}``."""

    id: str = Field(description="The DEM's id: name it in a plan as environment.terrain.dem_id")
    created_at: datetime = Field(description="When the service stored it (UTC)")
    name: str | None = Field(None, description="The operator's name for it, if given")
    file_bytes: int = Field(
        description="Size of the GeoTIFF as uploaded; GET with ?format=tiff gives it back"
    )


class TerrainPage(Output):
    """One page of stored DEMs, newest first."""

    items: list[TerrainInfo] = Field(description="The DEMs of this page")
    next_cursor: str | None = Field(
        None, description="Pass as ?cursor= for the next (older) page; None on the last page"
    )
