"""Reading a DEM: GeoTIFFs written with rasterio read back, and every bad one refused by name."""

from __future__ import annotations

import numpy as np
import pyproj
import pytest
from dem_files import LAT0, LON0, UTM, flat, ridge, site_tiff, tiff_bytes
from hypothesis import given, settings
from hypothesis import strategies as st
from rasterio.transform import from_origin

from planner.terrain.dem import MAX_HEIGHT_M, _check_pixels, bilinear_pixels, read_dem
from planner.terrain.errors import DemError

X0, Y0 = pyproj.Transformer.from_crs("EPSG:4326", UTM, always_xy=True).transform(LON0, LAT0)
SMALL = from_origin(X0 - 50.0, Y0 + 50.0, 5.0, 5.0)


def _refusal(data: bytes, **kwargs) -> DemError:
    with pytest.raises(DemError) as caught:
        read_dem(data, **kwargs)
    return caught.value


def test_a_utm_tiff_reads_back_with_its_heights_and_declared_datum():
    dem = read_dem(site_tiff(ridge), vertical_datum="egm96")
    assert dem.vertical_datum == "egm96"
    assert dem.pixel_size == (5.0, 5.0)
    assert pyproj.CRS.from_wkt(dem.crs_wkt).to_epsg() == 32633
    assert 300.0 <= np.nanmin(dem.heights_m) and np.nanmax(dem.heights_m) <= 312.0


def test_a_compound_crs_says_its_datum_and_wins_over_none():
    heights = np.full((20, 20), 250.0)
    for crs, datum in (("EPSG:32633+3855", "egm2008"), ("EPSG:32633+5773", "egm96")):
        dem = read_dem(tiff_bytes(heights, SMALL, crs))
        assert dem.vertical_datum == datum
        assert pyproj.CRS.from_wkt(dem.crs_wkt).to_epsg() == 32633  # the horizontal part


def test_a_datum_the_file_contradicts_is_refused():
    error = _refusal(
        tiff_bytes(np.zeros((8, 8)), SMALL, "EPSG:32633+5773"), vertical_datum="egm2008"
    )
    assert error.loc == "vertical_datum" and "egm96" in error.message


def test_no_datum_said_or_declared_asks_for_one():
    error = _refusal(site_tiff(flat))
    assert error.loc == "vertical_datum"
    assert "egm2008 for Copernicus GLO-30" in error.message and "egm96 for SRTM" in error.message


def test_not_a_tiff():
    png = b"\x89PNG\r\n\x1a\n" + bytes(100)
    error = _refusal(png, vertical_datum="egm96")
    assert "is not a TIFF" in error.message and "GeoTIFF" in error.message


def test_a_broken_tiff_is_not_readable():
    error = _refusal(b"II*\x00" + bytes(64), vertical_datum="egm96")
    assert "not a readable GeoTIFF" in error.message


def test_no_crs():
    error = _refusal(tiff_bytes(np.zeros((8, 8)), SMALL, None), vertical_datum="egm96")
    assert "has no CRS" in error.message and "-a_srs" in error.message


def test_too_many_pixels_names_the_count_and_the_limit():
    error = _refusal(site_tiff(flat), vertical_datum="egm96", max_pixels=10_000)
    assert "120 x 120 = 14400 pixels" in error.message and "the limit is 10000" in error.message
    assert (error.value, error.limit) == (14400, 10_000)


def test_too_many_bytes_names_the_limit():
    error = _refusal(site_tiff(flat), vertical_datum="egm96", max_bytes=10_000)
    assert "the limit is 10000 bytes" in error.message and "crop it" in error.message
    assert error.limit == 10_000 and error.value > error.limit


def test_more_than_one_band():
    error = _refusal(tiff_bytes(np.zeros((8, 8)), SMALL, UTM, bands=3), vertical_datum="egm96")
    assert "has 3 bands" in error.message and (error.value, error.limit) == (3, 1)


def test_an_implausible_height_is_refused_with_where():
    heights = np.full((20, 20), 300.0)
    heights[4, 7] = 32767.0  # an unmasked void marker
    error = _refusal(tiff_bytes(heights, SMALL, UTM), vertical_datum="egm96")
    assert "32767 m at row 4, column 7 (lat 49." in error.message
    assert error.limit == MAX_HEIGHT_M and "nodata" in error.message


def test_nodata_stays_nan_and_all_nodata_is_refused():
    heights = np.full((20, 20), 300.0)
    heights[2:5, 3:6] = -9999.0
    dem = read_dem(tiff_bytes(heights, SMALL, UTM, nodata=-9999.0), vertical_datum="egm96")
    assert np.isnan(dem.heights_m[2:5, 3:6]).all() and np.isfinite(dem.heights_m).sum() == 391
    empty = tiff_bytes(np.full((8, 8), -9999.0), SMALL, UTM, nodata=-9999.0)
    assert "every pixel is nodata" in _refusal(empty, vertical_datum="egm96").message


def test_integer_tiles_read_as_heights():
    heights = np.arange(64, dtype=np.int16).reshape(8, 8) + 200
    dem = read_dem(tiff_bytes(heights, SMALL, UTM, dtype="int16"), vertical_datum="ellipsoid")
    assert dem.heights_m.dtype == np.float64 and dem.heights_m[1, 2] == 210.0


@settings(max_examples=60)
@given(
    a=st.floats(-5, 5),
    b=st.floats(-5, 5),
    c=st.floats(-100, 100),
    row=st.floats(0, 9),
    col=st.floats(0, 14),
)
def test_bilinear_is_exact_on_a_plane(a, b, c, row, col):
    rows, cols = np.meshgrid(np.arange(10.0), np.arange(15.0), indexing="ij")
    heights = a * rows + b * cols + c
    got = bilinear_pixels(heights, np.array([row]), np.array([col]))[0]
    assert got == pytest.approx(a * row + b * col + c, abs=1e-9)


def test_bilinear_is_nan_off_the_centres_and_next_to_a_void():
    heights = np.ones((4, 4))
    heights[0, 0] = np.nan
    got = bilinear_pixels(heights, np.array([-0.1, 3.2, 0.5, 2.5]), np.array([1.0, 1.0, 0.5, 2.5]))
    assert np.isnan(got[:3]).all() and got[3] == 1.0


def test_complex_heights_are_refused():
    heights = np.full((8, 8), 300.0)
    error = _refusal(tiff_bytes(heights, SMALL, UTM, dtype="complex64"), vertical_datum="egm96")
    assert "complex64 values, not heights" in error.message and "Float32" in error.message


def test_a_pixel_of_no_size_is_refused():
    # GDAL writes no georeference for such a transform (the file then reads as "no CRS"):
    # the guard is for rasters handed over in memory, so it is called as read_dem calls it.
    with pytest.raises(DemError) as caught:
        _check_pixels(from_origin(X0, Y0, 0.0, 5.0), 8, 8, pyproj.CRS.from_user_input(UTM))
    assert "a pixel must have a width and a height" in caught.value.message


def test_a_geographic_raster_beyond_the_poles_is_refused():
    # Metres written as degrees: 5 "degree" pixels from latitude 50 run past the pole.
    metres_as_degrees = from_origin(14.0, 50.0 + 80.0, 5.0, 5.0)
    error = _refusal(
        tiff_bytes(np.full((8, 8), 300.0), metres_as_degrees, "EPSG:4326"),
        vertical_datum="egm96",
    )
    assert "reaches latitudes 90 to 130" in error.message
    assert error.limit == [-90.0, 90.0]
