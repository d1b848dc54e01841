"""A real DEM: an SRTM sample of Zion National Park (tests/data/dem/README.md), read, put
about a target in the canyon country, and checked against independent arithmetic."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import rasterio

from planner.model.scenario import Terrain
from planner.terrain.dem import read_dem
from planner.terrain.grid import Extent, default_spacing_m, local_grid
from planner.terrain.plane import fitted_plane, plane_against_dem
from planner.terrain.spline import profile_along, surface_of
from planner.terrain.surface import surface_about

SAMPLE = Path(__file__).parents[2] / "data" / "dem" / "srtm_zion.tif"
TARGET = (37.30, -113.05)


@pytest.fixture(scope="module")
def surface():
    return surface_about(read_dem(SAMPLE, vertical_datum="egm96"), *TARGET)


def test_the_sample_reads_as_srtm():
    dem = read_dem(SAMPLE, vertical_datum="egm96")
    assert dem.shape == (457, 465) and dem.vertical_datum == "egm96"
    assert dem.pixel_size == pytest.approx((3 / 3600, 3 / 3600), rel=1e-6)
    assert 1000.0 < np.nanmin(dem.heights_m) < np.nanmax(dem.heights_m) < 2900.0


def test_the_targets_height_is_the_four_pixels_bilinear(surface):
    lat, lon = TARGET
    with rasterio.open(SAMPLE) as dataset:
        heights = dataset.read(1).astype(float)
        inverse = ~dataset.transform
        col = inverse.a * lon + inverse.b * lat + inverse.c
        row = inverse.d * lon + inverse.e * lat + inverse.f
    r, c = row - 0.5, col - 0.5
    i, j = int(np.floor(r)), int(np.floor(c))
    fr, fc = r - i, c - j
    expected = (
        heights[i, j] * (1 - fr) * (1 - fc)
        + heights[i, j + 1] * (1 - fr) * fc
        + heights[i + 1, j] * fr * (1 - fc)
        + heights[i + 1, j + 1] * fr * fc
    )
    assert surface.target_height.value_m == pytest.approx(expected, abs=1e-6)
    assert surface.target_height.datum == "egm96"
    # The EGM96 undulation there (about -22.6 m) lifts the ENU origin onto the ellipsoid.
    assert surface.origin.h_ellipsoid_m == pytest.approx(expected + surface.undulation_m)
    assert -25.0 < surface.undulation_m < -20.0


def test_a_local_grid_and_its_interpolants_on_real_ground(surface):
    assert default_spacing_m(surface) == pytest.approx(73.8, abs=0.2)
    grid = local_grid(surface, Extent.around(400.0), 10.0)
    assert grid.height_m(0.0, 0.0) == pytest.approx(0.0, abs=1e-6)
    relief = grid.heights_m.max() - grid.heights_m.min()
    assert relief > 50.0  # canyon country, not a plane
    spline = surface_of(grid)
    rng = np.random.default_rng(11)
    e, n = rng.uniform(-390, 390, 400), rng.uniform(-390, 390, 400)
    error = np.abs(spline.height_m(e, n) - surface.height_m(e, n))
    # On a 10 m grid of a 74 x 93 m raster the spline stays within a metre of the raster.
    assert error.max() < 1.0
    profile = profile_along(surface, 60.0, -300.0, 150.0, 226)
    px = rng.uniform(-300, 150, 300)
    psi = np.radians(60.0)
    raw = surface.height_m(px * np.sin(psi), px * np.cos(psi))
    assert np.abs(profile.height_m(px) - raw).max() < 1.0


def test_the_plane_check_on_real_ground_agrees_with_the_samples(surface):
    grid = local_grid(surface, Extent.around(300.0), 10.0)
    plane = fitted_plane(grid, 300.0)
    check = plane_against_dem(surface, plane, 0.0, 3.0, -250.0, 150.0, step_m=1.0)
    inside = check.ground_m >= check.plane_m + 3.0
    assert sum(s.px_to_m - s.px_from_m + 1.0 for s in check.strikes) == pytest.approx(inside.sum())
    level = plane_against_dem(surface, Terrain(0.0, 0.0), 0.0, 3.0, -250.0, 150.0)
    assert level.describe().startswith("along 0.0 deg a plan 3 m above the terrain plane")
