"""A loaded site: the DEM (stored on the service, read here to draw), the target, obstacles.

The frame is the planner's on a real site: ENU about the target's ground. The ground
drawn is the DEM sampled on a regular grid about the target at its own resolution (or
finer, for a coarse DEM over a small site), decimated to a vertex budget; picking a new
target samples it again about it. A request over the DEM names the service's id as
``environment.terrain.dem_id`` (a level plane otherwise: the schema refuses both), the
target by WGS84 with the DEM's height there (:func:`over_dem`) and the obstacles as they
were uploaded.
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
from viewer.geometry.site.graticule import GeoOrigin
from viewer.geometry.site.ground import Ground, decimated
from viewer.site.features import Placed, place
from viewer.site.raster import Raster, RasterGround, SiteInputError, ground_about

VERTEX_BUDGET = 40_000
"""At most this many mesh vertices (200 x 200): a software renderer draws it smoothly."""
MIN_NODES_ACROSS = 41
"""A coarse DEM (SRTM's 90 m) over a small site is resampled this fine (bilinear)."""
METRES_PER_DEGREE = 111_320.0

__all__ = ["SiteGround", "SiteInputError", "site_about", "read_obstacles_file", "over_dem"]


@dataclass(frozen=True)
class SiteGround:
    """The DEM about one target: the grid drawn and where its frame stands."""

    ground: Ground
    origin: GeoOrigin
    surface: RasterGround


def pixel_m(raster: Raster, lat_deg: float) -> float:
    """The raster's finer pixel side in metres (degrees taken at ``lat_deg``)."""
    a, e = abs(raster.transform.a), abs(raster.transform.e)
    if raster.crs.is_geographic:
        return min(a * METRES_PER_DEGREE * math.cos(math.radians(lat_deg)), e * METRES_PER_DEGREE)
    return min(a, e) * raster.crs.axis_info[0].unit_conversion_factor


def site_about(
    raster: Raster, lat_deg: float, lon_deg: float, half_m: float, budget: int = VERTEX_BUDGET
) -> SiteGround:
    """The DEM sampled about a target (module docstring), voids and the area off the
    raster trimmed from the edges; raises SiteInputError when the target has no height."""
    surface = ground_about(raster, lat_deg, lon_deg)
    step = min(pixel_m(raster, lat_deg), 2.0 * half_m / (MIN_NODES_ACROSS - 1))
    nodes = int(math.ceil(half_m / step))
    while (2 * nodes + 1) ** 2 > 16 * budget:  # sample no finer than decimation needs
        step, nodes = 2 * step, int(math.ceil(half_m / (2 * step)))
    ticks = np.asarray(step * np.arange(-nodes, nodes + 1), dtype=np.float64)
    e, n = np.meshgrid(ticks, ticks, indexing="ij")
    heights = surface.height_m(e, n)
    rows, cols = np.isfinite(heights).any(axis=1), np.isfinite(heights).any(axis=0)
    ground = Ground(ticks[rows], ticks[cols], heights[np.ix_(rows, cols)])
    return SiteGround(decimated(ground, budget), surface.origin, surface)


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


def obstacles_about(obstacles: schemas.Obstacles, site: SiteGround) -> Placed:
    """The obstacles in the site's ENU frame, on its ground, as the planner places them."""
    return place(obstacles, site.origin, site.surface.height_m)


def over_dem(
    fields: dict[str, Any],
    dem: schemas.TerrainInfo | None,
    target: GeoOrigin | None,
    obstacles: schemas.Obstacles | None,
) -> dict[str, Any]:
    """A request's fields over the DEM and with the obstacles (module docstring).

    The target's ``alt_m`` is null: the planner takes the target's ground from the DEM, in
    the DEM's own datum, and writes it into the plan's request."""
    out = copy.deepcopy(fields)
    environment = out.setdefault("environment", {})
    if dem is not None and target is not None:
        environment["terrain"] = {"dem_id": dem.id}
        out["target"] = {
            "lat_deg": target.lat_deg,
            "lon_deg": target.lon_deg,
            "alt_m": None,
        }
    if obstacles is not None:
        environment["obstacles"] = obstacles.model_dump(mode="json", exclude_none=True)
    return out
