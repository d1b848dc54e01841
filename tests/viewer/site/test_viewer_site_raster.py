"""The viewer draws the ground and the obstacles the service plans over: its raster reader
and placing against the planner's own (planner.terrain.surface, planner.airspace)."""

from __future__ import annotations

import numpy as np
import pytest
from dem_files import LAT0, LON0, SRTM_ZION, site_tiff
from site_files import hill, obstacles_geojson

import schemas
from planner.airspace.obstacles import obstacles_in_enu
from planner.terrain.coordinates import Origin
from planner.terrain.dem import read_dem
from planner.terrain.surface import surface_about
from viewer.site.features import place
from viewer.site.raster import SiteInputError, ground_about, raster_centre, read_raster
from viewer.site.session import site_about


@pytest.mark.parametrize("crs", ["EPSG:32633", "EPSG:4326"])
def test_the_viewers_ground_is_the_planners_surface(crs):
    tiff = site_tiff(hill, crs=crs, half_m=300.0, step_m=10.0)
    lat, lon = LAT0 + 0.0004, LON0 - 0.0007
    planner = surface_about(read_dem(tiff, vertical_datum="egm96"), lat, lon)
    viewer = ground_about(read_raster(tiff, "hill.tif"), lat, lon)
    rng = np.random.default_rng(7)
    east, north = rng.uniform(-200.0, 200.0, (2, 200))
    assert np.allclose(viewer.height_m(east, north), planner.height_m(east, north), atol=2e-3)
    assert np.isnan(viewer.height_m(900.0, 0.0))


def test_the_real_srtm_sample_is_drawn_about_its_middle_within_the_vertex_budget():
    raster = read_raster(SRTM_ZION.read_bytes(), SRTM_ZION.name)
    lat, lon = raster_centre(raster)
    site = site_about(raster, lat, lon, half_m=400.0, budget=2_000)
    planner = surface_about(read_dem(SRTM_ZION, vertical_datum="egm96"), lat, lon)
    ground = site.ground
    assert ground.heights_m.size <= 2_000 and np.isfinite(ground.heights_m).all()
    e, n = np.meshgrid(ground.east_m[::5], ground.north_m[::5], indexing="ij")
    assert np.allclose(ground.heights_m[::5, ::5], planner.height_m(e, n), atol=2e-3)
    with pytest.raises(SiteInputError, match="no height at lat 10.000000"):
        ground_about(raster, 10.0, 10.0)
    with pytest.raises(SiteInputError, match="not a readable GeoTIFF"):
        read_raster(b"not a tiff", "junk.tif")


def test_obstacles_stand_where_the_planner_puts_them():
    tiff = site_tiff(hill, half_m=400.0, step_m=10.0)
    surface = surface_about(read_dem(tiff, vertical_datum="egm96"), LAT0, LON0)
    viewer_ground = ground_about(read_raster(tiff, "hill.tif"), LAT0, LON0)
    collection = schemas.Obstacles.model_validate(obstacles_geojson())
    o = surface.origin
    theirs = obstacles_in_enu(
        collection, Origin(o.lat_deg, o.lon_deg, o.h_ellipsoid_m), surface.height_m
    )
    ours = place(collection, viewer_ground.origin, viewer_ground.height_m)
    assert [p.name for p in ours.prisms] == [p.name for p in theirs.prisms] == ["barn"]
    assert ours.prisms[0].top_m == pytest.approx(theirs.prisms[0].top_m, abs=5e-3)
    ring = np.asarray(theirs.prisms[0].polygon.exterior.coords)
    assert np.allclose(ours.prisms[0].ring, ring, atol=1e-3)
    assert np.allclose(ours.wires[0].points_m, theirs.wires[0].points_m, atol=5e-3)
    assert ours.wires[0].radius_m == theirs.wires[0].radius_m == 3.0
    assert np.allclose(
        ours.no_fly[0].ring, np.asarray(theirs.no_fly[0].polygon.exterior.coords), atol=1e-3
    )
