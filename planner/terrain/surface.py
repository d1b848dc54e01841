"""The DEM at full resolution in the planner's ENU frame: the verifier's ground.

:class:`Surface` answers "how high is the ground at (east, north), above
the target's ground?" from the raw raster, bilinear between its pixel
centres, vectorised in numpy: the ENU point's WGS84 position (pymap3d), that
position in the DEM's CRS (pyproj), the raster's bilinear height there, and
that ground point's ENU height. The last step keeps the earth's curvature
(2 cm at 500 m) so that the surface is the one the ENU frame sees.

The target's own height is the DEM's at its WGS84 position, bilinear, in the
DEM's datum (:attr:`Surface.target_height`). The geoid undulation is taken
at the target and held over the site: it changes by millimetres over a
kilometre, and where the geoid's grid is missing N = 0 changes the ENU
heights by less still (relative heights do not depend on it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from planner.terrain import geoid
from planner.terrain.coordinates import AbsoluteHeight, Origin, enu_of, geodetic_of, undulation_m
from planner.terrain.dem import Dem
from planner.terrain.errors import CoverageError


@dataclass(frozen=True)
class Surface:
    """A DEM about a target: heights (m) above the target's ground at ENU points."""

    dem: Dem
    origin: Origin
    """The target's ground on the ellipsoid (the ENU frame's origin)."""
    target_height: AbsoluteHeight
    """The target's ground in the DEM's datum (bilinear at its WGS84 position)."""
    undulation_m: float
    """The geoid undulation N held over the site (0 for an ellipsoidal DEM or no grid)."""

    def raw_m(self, lat_deg: Any, lon_deg: Any) -> np.ndarray:
        """The DEM's own heights (its datum) at WGS84 points, bilinear; NaN off it."""
        import pyproj

        # A transformer per call: pyproj's are not to be shared between threads.
        to_dem = pyproj.Transformer.from_crs("EPSG:4326", self.dem.crs, always_xy=True)
        x, y = to_dem.transform(np.asarray(lon_deg, float), np.asarray(lat_deg, float))
        return self.dem.bilinear(x, y)

    def height_m(self, east: Any, north: Any) -> np.ndarray:
        """The ground's ENU height (m, above the target's ground) under ENU points;
        NaN off the DEM or where it has no data."""
        east = np.asarray(east, dtype=float)
        north = np.asarray(north, dtype=float)
        lat, lon, _ = geodetic_of(self.origin, east, north, np.zeros_like(east))
        raw = self.raw_m(lat, lon)
        _, _, up = enu_of(self.origin, lat, lon, raw + self.undulation_m)
        return np.asarray(up, dtype=float)


def surface_about(dem: Dem, lat_deg: float, lon_deg: float) -> Surface:
    """The DEM about a target at WGS84 (lat, lon), whose ground height the DEM gives.

    Raises
    ------
    CoverageError
        When the DEM has no height at the target (off the raster or no data).
    """
    probe = Surface(dem, Origin(lat_deg, lon_deg), AbsoluteHeight(0.0, dem.vertical_datum), 0.0)
    height = float(probe.raw_m(lat_deg, lon_deg))
    if not np.isfinite(height):
        raise CoverageError(
            "target",
            f"the DEM has no height at the target (lat {lat_deg:.6f}, lon {lon_deg:.6f}): it is "
            "off the raster or in a void; give a DEM that covers the target",
            [lat_deg, lon_deg],
        )
    datum = dem.vertical_datum
    try:
        n = undulation_m(lat_deg, lon_deg, datum)
    except geoid.GeoidUnavailable:
        n = 0.0  # Relative heights do not depend on it (module docstring).
    return Surface(dem, Origin(lat_deg, lon_deg, height + n), AbsoluteHeight(height, datum), n)
