"""The solver's interpolants: through the raw raster within its resolution, differentiable,
and the same function whatever site's coefficients it is given; the plane against a DEM."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from synthetic_dems import LAT0, LON0, UTM, cliff, ridge, site_tiff, slope, valley

from planner.model.scenario import Terrain
from planner.terrain.dem import read_dem
from planner.terrain.grid import Extent, local_grid
from planner.terrain.plane import fitted_plane, plane_against_dem
from planner.terrain.spline import (
    ProfileParameters,
    SurfaceParameters,
    fit_coefficients,
    profile_along,
    profile_function,
    surface_of,
)
from planner.terrain.surface import surface_about

RNG = np.random.default_rng(7)


def _surface(site, step_m=2.5):
    dem = read_dem(site_tiff(site, UTM, half_m=250.0, step_m=step_m), vertical_datum="egm96")
    return surface_about(dem, LAT0, LON0)


@pytest.fixture(scope="module", params=[ridge, valley, cliff], ids=lambda s: s.__name__)
def site(request):
    surface = _surface(request.param)
    return surface, local_grid(surface, Extent.around(100.0), 2.5)


def _local_relief(grid, east, north):
    """The largest height step between neighbouring grid nodes about each point: what the
    grid can resolve there."""
    i = np.clip(np.searchsorted(grid.east_m, east) - 1, 1, len(grid.east_m) - 3)
    j = np.clip(np.searchsorted(grid.north_m, north) - 1, 1, len(grid.north_m) - 3)
    block = np.stack([grid.heights_m[i + a, j + b] for a in (-1, 0, 1, 2) for b in (-1, 0, 1, 2)])
    return block.max(axis=0) - block.min(axis=0)


def test_the_surface_interpolant_matches_the_raw_raster_within_its_resolution(site):
    surface, grid = site
    spline = surface_of(grid)
    east, north = np.meshgrid(grid.east_m, grid.north_m, indexing="ij")
    assert np.abs(spline.height_m(east, north) - grid.heights_m).max() < 1e-9  # through nodes
    e, n = RNG.uniform(-95, 95, 300), RNG.uniform(-95, 95, 300)
    error = np.abs(spline.height_m(e, n) - surface.height_m(e, n))
    assert (error <= 0.1 * _local_relief(grid, e, n) + 0.02).all()
    assert error.max() < 0.25


def test_the_profile_matches_the_raw_raster_along_its_heading(site):
    surface, _ = site
    for heading in (0.0, 135.0, 250.0):
        profile = profile_along(surface, heading, -90.0, 90.0, 181)
        px = RNG.uniform(-90, 90, 400)
        psi = np.radians(heading)
        raw = surface.height_m(px * np.sin(psi), px * np.cos(psi))
        assert np.abs(profile.height_m(px) - raw).max() < 0.1


def test_the_interpolants_are_differentiable_in_casadi():
    grid = local_grid(_surface(slope), Extent.around(60.0), 5.0)
    spline = surface_of(grid)
    e, n = ca.SX.sym("e"), ca.SX.sym("n")
    height = spline.height_m(e, n)
    gradient = ca.Function("g", [e, n], [ca.jacobian(height, ca.vertcat(e, n))])
    # The synthetic slope is 20 % uphill towards 30 degrees: r = 0.2 (sin 30, cos 30).
    assert np.asarray(gradient(10.0, -20.0)).ravel() == pytest.approx([0.1, 0.1732], abs=2e-3)
    profile = profile_along(_surface(slope), 30.0, -50.0, 50.0, 101)
    px = ca.SX.sym("px")
    h = profile.height_m(px)
    slope_fn = ca.Function("s", [px], [ca.jacobian(h, px), ca.hessian(h, px)[0]])
    rise, curvature = slope_fn(12.3)
    assert float(rise) == pytest.approx(0.2, abs=2e-3) and abs(float(curvature)) < 1e-3


def test_one_compiled_function_serves_any_sites_coefficients():
    # The problem's p carries the profile: the same function, two sites, two answers.
    samples = 121
    p = ca.SX.sym("p", ProfileParameters.size(samples))
    px = ca.SX.sym("px")
    symbolic = ProfileParameters.symbols(p, samples)
    h = symbolic.height_m(px)
    fn = ca.Function("terrain_at", [px, p], [h, ca.jacobian(h, px)])
    for site in (ridge, cliff):
        profile = profile_along(_surface(site), 0.0, -60.0, 60.0, samples)
        for x in (-22.0, 0.0, 25.0):
            value, _ = fn(x, profile.pack())
            assert float(value) == pytest.approx(float(profile.height_m(x)), abs=1e-12)
    assert profile_function(samples) is profile_function(samples)  # built once per size


def test_surface_parameters_pack_and_unpack():
    grid = local_grid(_surface(valley), Extent.around(40.0), 5.0)
    spline = surface_of(grid)
    p = ca.SX.sym("p", SurfaceParameters.size(spline.shape))
    e, n = ca.SX.sym("e"), ca.SX.sym("n")
    fn = ca.Function("h", [e, n, p], [SurfaceParameters.symbols(p, spline.shape).height_m(e, n)])
    assert float(fn(7.0, -3.0, spline.pack())) == pytest.approx(float(spline.height_m(7.0, -3.0)))


def test_casadi_and_the_numeric_path_are_one_spline():
    grid = local_grid(_surface(cliff), Extent.around(40.0), 5.0)
    spline = surface_of(grid)
    e, n = ca.SX.sym("e"), ca.SX.sym("n")
    fn = ca.Function("h", [e, n], [spline.height_m(e, n)])
    for x, y in RNG.uniform(-45, 45, (20, 2)):  # the last ones off the grid: clamped alike
        assert float(fn(x, y)) == pytest.approx(float(spline.height_m(x, y)), abs=1e-9)
    profile = profile_along(_surface(cliff), 20.0, -30.0, 50.0, 41)
    px = ca.SX.sym("px")
    fp = ca.Function("p", [px], [profile.height_m(px)])
    for x in RNG.uniform(-35, 55, 20):
        assert float(fp(x)) == pytest.approx(float(profile.height_m(x)), abs=1e-9)


def test_outside_the_samples_the_ground_keeps_its_edge():
    profile = ProfileParameters(0.0, 1.0, fit_coefficients(np.arange(10.0)))
    assert profile.height_m(np.array([-5.0, 0.0, 9.0, 20.0])) == pytest.approx([0, 0, 9, 9])


@settings(max_examples=40)
@given(st.lists(st.floats(-50, 50), min_size=4, max_size=30))
def test_the_fit_passes_through_every_sample(values):
    profile = ProfileParameters(-3.0, 0.5, fit_coefficients(np.array(values)))
    px = -3.0 + 0.5 * np.arange(len(values))
    assert profile.height_m(px) == pytest.approx(values, abs=1e-6)


def test_the_plane_flies_into_a_ridge_the_dem_has():
    surface = _surface(ridge)
    check = plane_against_dem(surface, Terrain(0.0, 0.0), 0.0, 3.0, -60.0, 60.0)
    assert not check.clear and len(check.strikes) == 1
    strike = check.strikes[0]
    # 12 exp(-((n + 22) / 10)^2) >= 3 between n = -22 -+ 10 sqrt(ln 4) = -33.8 .. -10.2.
    assert strike.px_from_m == pytest.approx(-33.8, abs=0.6)
    assert strike.px_to_m == pytest.approx(-10.2, abs=0.6)
    assert strike.depth_m == pytest.approx(9.0, abs=0.2) and strike.worst_px_m == pytest.approx(
        -22.0, abs=0.6
    )
    assert "would hit the DEM" in check.describe() and "before the target" in check.describe()
    # Along the ridge (east) the plane is clear.
    assert plane_against_dem(surface, Terrain(0.0, 0.0), 90.0, 3.0, -60.0, 60.0).clear


def test_the_fitted_plane_of_a_slope_is_that_slope():
    grid = local_grid(_surface(slope), Extent.around(80.0), 5.0)
    plane = fitted_plane(grid, 80.0)
    assert plane.grade_percent == pytest.approx(20.0, abs=0.1)
    assert plane.uphill_bearing_deg == pytest.approx(30.0, abs=0.2)
