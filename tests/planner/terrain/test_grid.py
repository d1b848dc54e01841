"""The local ENU grid: one surface in UTM and in WGS84 gives one grid; coverage is refused by name.

The rasters sample analytic sites through PROJ's topocentric conversion
(``synthetic_dems``); the planner goes back through pymap3d, so agreement
with the analytic heights checks the whole chain independently.
"""

from __future__ import annotations

import numpy as np
import pytest
from synthetic_dems import (
    LAT0,
    LON0,
    UTM,
    cliff,
    ridge,
    site_tiff,
    slope,
    tiff_bytes,
    topocentric,
    valley,
)

from planner.terrain.coordinates import enu_of
from planner.terrain.dem import read_dem
from planner.terrain.errors import CoverageError
from planner.terrain.grid import Extent, default_spacing_m, local_grid, manoeuvre_extent
from planner.terrain.surface import surface_about

EARTH_RADIUS_M = 6_371_000.0
EXTENT = Extent.around(200.0)
WGS84 = "EPSG:4326"


def _grid(site, crs, step_m=2.5, spacing_m=2.0, extent=EXTENT):
    dem = read_dem(site_tiff(site, crs, half_m=250.0, step_m=step_m), vertical_datum="egm96")
    return local_grid(surface_about(dem, LAT0, LON0), extent, spacing_m)


def _analytic(site, grid):
    east, north = np.meshgrid(grid.east_m, grid.north_m, indexing="ij")
    curvature = (east**2 + north**2) / (2 * EARTH_RADIUS_M)
    return site(east, north) - site(np.zeros(1), np.zeros(1)) - curvature


@pytest.mark.parametrize("site", [ridge, valley, cliff, slope], ids=lambda s: s.__name__)
def test_the_same_dem_in_utm_and_in_wgs84_gives_the_same_grid(site):
    utm, geographic = _grid(site, UTM), _grid(site, WGS84)
    assert np.abs(utm.heights_m - geographic.heights_m).max() < 0.5
    for grid in (utm, geographic):
        # Each within what bilinear on 2.5 m pixels can resolve of the analytic site.
        assert np.abs(grid.heights_m - _analytic(site, grid)).max() < 0.35


def test_the_grid_is_relative_to_the_targets_ground_in_its_datum():
    grid = _grid(ridge, UTM)
    assert grid.target_height.datum == "egm96"
    assert grid.target_height.value_m == pytest.approx(300.0 + ridge(0.0, 0.0), abs=0.02)
    assert grid.height_m(0.0, 0.0) == pytest.approx(0.0, abs=0.02)


def test_enu_matches_proj_topocentric():
    lat = LAT0 + np.array([0.001, -0.002, 0.0015])
    lon = LON0 + np.array([0.002, 0.001, -0.003])
    h = np.array([10.0, 50.0, -5.0])
    from planner.terrain.coordinates import Origin

    ours = np.array(enu_of(Origin(LAT0, LON0, 0.0), lat, lon, h))
    proj = np.array(topocentric().transform(lon, lat, h))
    assert np.abs(ours - proj).max() < 1e-6


def test_a_dem_short_of_the_manoeuvre_says_how_far_and_where():
    dem = read_dem(site_tiff(ridge, UTM, half_m=150.0), vertical_datum="egm96")
    with pytest.raises(CoverageError) as caught:
        local_grid(surface_about(dem, LAT0, LON0), Extent(-100.0, 100.0, -260.0, 60.0), 5.0)
    message = caught.value.message
    assert message.startswith("does not cover the manoeuvre: it must reach")
    assert "260 m south of the target (it reaches 150 m)" in message
    assert "north of the target" not in message  # 60 m north is covered
    assert caught.value.limit["south"] == pytest.approx(260.0, abs=1.0)


def test_a_void_under_the_manoeuvre_says_where():
    heights, transform = _raster_with_a_void()
    dem = read_dem(tiff_bytes(heights, transform, UTM, nodata=-9999.0), vertical_datum="egm96")
    with pytest.raises(CoverageError) as caught:
        local_grid(surface_about(dem, LAT0, LON0), Extent.around(80.0), 5.0)
    assert "has no data under the manoeuvre" in caught.value.message
    assert "gdal_fillnodata" in caught.value.message


def _raster_with_a_void():
    from synthetic_dems import raster_of

    heights, transform = raster_of(ridge, UTM, 150.0, 5.0)
    heights[20:24, 30:34] = -9999.0  # about 40 m north-west of the target
    return heights, transform


def test_a_target_off_the_dem_is_refused():
    dem = read_dem(site_tiff(ridge, UTM, half_m=100.0), vertical_datum="egm96")
    with pytest.raises(CoverageError) as caught:
        surface_about(dem, LAT0 + 0.01, LON0)
    assert caught.value.loc == "target" and "no height at the target" in caught.value.message


def test_default_spacing_is_the_dems_pixel_in_metres():
    for crs in (UTM, WGS84):
        dem = read_dem(site_tiff(ridge, crs, step_m=5.0), vertical_datum="egm96")
        assert default_spacing_m(surface_about(dem, LAT0, LON0)) == pytest.approx(5.0, rel=0.01)


def test_a_fixed_headings_extent_is_its_corridor():
    extent = manoeuvre_extent(40.0, 60.0, heading_deg=90.0, margin_m=10.0)
    assert extent == Extent(-50.0, 70.0, pytest.approx(-10.0), pytest.approx(10.0))
    assert manoeuvre_extent(40.0, 60.0, margin_m=10.0) == Extent.around(70.0)
