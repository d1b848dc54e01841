"""A loaded site: the DEM (read here and stored on the service), the target on it, obstacles.

The frame is the planner's on a real site: ENU about the target's ground
(``planner.terrain.surface``). The ground drawn is the DEM sampled on a regular grid
about the target at its own resolution (or finer, for a coarse DEM over a small
site), decimated to a vertex budget; picking a new target samples it again about it.
A request over the DEM names the service's id as ``environment.terrain.dem_id`` (a
level plane otherwise: the schema refuses both), the target by WGS84 with ``alt_m``
null (the DEM's height there) and the obstacles as they were uploaded.
"""

from __future__ import annotations

import copy
import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pydantic

import schemas
from planner.airspace.obstacles import SiteObstacles, obstacles_in_enu
from planner.terrain.coordinates import Origin
from planner.terrain.dem import Dem, VerticalDatum, read_dem
from planner.terrain.errors import SiteError
from planner.terrain.grid import default_spacing_m
from planner.terrain.surface import Surface, surface_about
from viewer.geometry.site.graticule import GeoOrigin
from viewer.geometry.site.ground import Ground, decimated

VERTEX_BUDGET = 40_000
"""At most this many mesh vertices (200 x 200): a software renderer draws it smoothly."""
MIN_NODES_ACROSS = 41
"""A coarse DEM (SRTM's 90 m) over a small site is resampled this fine (bilinear)."""


class SiteInputError(ValueError):
    """A file the Site folder cannot use; the message says which and what to change."""


@dataclass(frozen=True)
class SiteGround:
    """The DEM about one target: the grid drawn and where its frame stands."""

    ground: Ground
    origin: GeoOrigin
    surface: Surface


def read_dem_file(content: bytes, name: str, datum: VerticalDatum | None) -> Dem:
    """The DEM of an uploaded file, checked as the service checks it."""
    try:
        return read_dem(content, vertical_datum=datum)
    except SiteError as exc:
        raise SiteInputError(f"{name}: {exc.message} (field {exc.loc})") from None


def dem_centre(dem: Dem) -> tuple[float, float]:
    """The WGS84 (lat, lon) of the raster's middle pixel with data nearest its centre."""
    import pyproj

    rows, cols = dem.heights_m.shape
    r, c = np.nonzero(np.isfinite(dem.heights_m))
    k = int(np.argmin((r - rows / 2) ** 2 + (c - cols / 2) ** 2))
    x, y = dem.transform @ (c[k] + 0.5, r[k] + 0.5)
    to_wgs84 = pyproj.Transformer.from_crs(dem.crs, "EPSG:4326", always_xy=True)
    lon, lat = to_wgs84.transform(x, y)
    return float(lat), float(lon)


def ground_about(
    dem: Dem, lat_deg: float, lon_deg: float, half_m: float, budget: int = VERTEX_BUDGET
) -> SiteGround:
    """The DEM sampled about a target (module docstring), voids and the area off the
    raster trimmed from the edges; raises SiteInputError when the target has no height."""
    try:
        surface = surface_about(dem, lat_deg, lon_deg)
    except SiteError as exc:
        raise SiteInputError(exc.message) from None
    step = min(default_spacing_m(surface), 2.0 * half_m / (MIN_NODES_ACROSS - 1))
    nodes = int(math.ceil(half_m / step))
    ticks = step * np.arange(-nodes, nodes + 1)
    e, n = np.meshgrid(ticks, ticks, indexing="ij")
    heights = surface.height_m(e, n)
    rows, cols = np.isfinite(heights).any(axis=1), np.isfinite(heights).any(axis=0)
    ground = Ground(ticks[rows], ticks[cols], heights[np.ix_(rows, cols)])
    o = surface.origin
    return SiteGround(
        decimated(ground, budget), GeoOrigin(o.lat_deg, o.lon_deg, o.h_ellipsoid_m), surface
    )


def read_obstacles_file(content: bytes, name: str) -> schemas.Obstacles:
    """An uploaded GeoJSON as ``schemas.Obstacles``; the first problem named by field."""
    try:
        return schemas.Obstacles.model_validate(json.loads(content))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise SiteInputError(
            f"{name} is not JSON ({exc}); give a GeoJSON FeatureCollection"
        ) from None
    except pydantic.ValidationError as exc:
        first = exc.errors()[0]
        # A whole-collection check names its feature itself ("features[0]: ...").
        where = "".join(f"{p}: " for p in [".".join(str(p) for p in first["loc"])] if p)
        message = str(first["msg"]).removeprefix("Value error, ")
        more = f" (and {exc.error_count() - 1} more)" if exc.error_count() > 1 else ""
        raise SiteInputError(f"{name}: {where}{message}{more}") from None


def obstacles_about(obstacles: schemas.Obstacles, site: SiteGround) -> SiteObstacles:
    """The obstacles in the site's ENU frame, on its ground, as the planner places them."""
    o = site.origin
    try:
        return obstacles_in_enu(
            obstacles, Origin(o.lat_deg, o.lon_deg, o.h_ellipsoid_m), site.surface.height_m
        )
    except SiteError as exc:
        raise SiteInputError(f"{exc.loc}: {exc.message}") from None


def over_dem(
    fields: dict[str, Any],
    dem_id: str | None,
    target: GeoOrigin | None,
    obstacles: schemas.Obstacles | None,
) -> dict[str, Any]:
    """A request's fields over the DEM and with the obstacles (module docstring)."""
    out = copy.deepcopy(fields)
    environment = out.setdefault("environment", {})
    if dem_id is not None and target is not None:
        environment["terrain"] = {"dem_id": dem_id}
        out["target"] = {"lat_deg": target.lat_deg, "lon_deg": target.lon_deg, "alt_m": None}
    if obstacles is not None:
        environment["obstacles"] = obstacles.model_dump(mode="json", exclude_none=True)
    return out
