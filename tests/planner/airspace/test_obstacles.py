"""Obstacles from GeoJSON: ENU geometry, every bad polygon refused by name, smooth distances
below the exact ones where they are positive, and differentiable."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from dem_files import LAT0, LON0, UTM, ridge, site_tiff
from hypothesis import given, settings
from hypothesis import strategies as st

import schemas
from planner import ScenarioError, check_request
from planner.airspace.clearance import exact_clearance_m, smooth_clearance_m
from planner.airspace.obstacles import obstacles_in_enu
from planner.terrain.coordinates import Origin, geodetic_of
from planner.terrain.dem import read_dem
from planner.terrain.errors import ObstacleError
from planner.terrain.surface import surface_about

ORIGIN = Origin(LAT0, LON0, 300.0)


def _lonlat(east, north) -> list[list[float]]:
    lat, lon, _ = geodetic_of(
        ORIGIN, np.asarray(east, float), np.asarray(north, float), 0 * np.asarray(east, float)
    )
    return [[float(a), float(b)] for a, b in zip(lon, lat, strict=True)]


def _feature(kind, east, north, **props):
    coordinates = _lonlat(east, north)
    geometry = (
        {"type": "LineString", "coordinates": coordinates}
        if kind == "power_line"
        else {"type": "Polygon", "coordinates": [coordinates]}
    )
    return {"type": "Feature", "geometry": geometry, "properties": {"kind": kind, **props}}


BARN = _feature(
    "obstacle",
    [10, 40, 40, 25, 25, 10, 10],
    [-30, -30, -10, -10, -20, -20, -30],
    height_m=12.0,
    name="barn",
)  # an L, 10-40 m east, 10-30 m south of the target
LINE = _feature("power_line", [-80, 80], [30, 40], height_m=15.0, radius_m=2.0)
ZONE = _feature("no_fly", [-60, -30, -30, -60, -60], [-60, -60, -30, -30, -60], name="school")


def _collection(*features) -> dict:
    return {"type": "FeatureCollection", "features": list(features)}


def _site(*features, ground=None):
    return obstacles_in_enu(
        schemas.Obstacles.model_validate(_collection(*features)), ORIGIN, ground
    )


def test_geojson_becomes_named_enu_geometry():
    site = _site(BARN, LINE, ZONE)
    assert site.names == ("barn", "feature 1", "school") and len(site) == 3
    barn = site.prisms[0]
    assert barn.polygon.area == pytest.approx(450.0, abs=0.01) and barn.top_m == 12.0
    assert np.abs(site.wires[0].points_m[:, :2] - [[-80, 30], [80, 40]]).max() < 1e-6
    assert site.wires[0].points_m[:, 2] == pytest.approx([15.0, 15.0])
    assert site.no_fly[0].polygon.bounds == pytest.approx((-60, -60, -30, -30), abs=1e-6)


def test_heights_stand_on_the_dems_ground():
    surface = surface_about(read_dem(site_tiff(ridge, UTM), vertical_datum="egm96"), LAT0, LON0)
    hill = _feature("obstacle", [-10, 10, 10, -10, -10], [-27, -27, -17, -17, -27], height_m=5.0)
    site = _site(hill, LINE, ground=surface.height_m)
    # The highest ground under the hut is the ridge's crest (at 22 m south), as the DEM has it.
    e, n = np.meshgrid(np.linspace(-10, 10, 81), np.linspace(-27, -17, 41))
    crest = surface.height_m(e, n).max()
    assert crest > 11.0 and site.prisms[0].top_m == pytest.approx(crest + 5.0, abs=0.05)
    assert site.wires[0].points_m[:, 2] == pytest.approx(
        surface.height_m(*site.wires[0].points_m[:, :2].T) + 15.0
    )


def _refused(*features) -> ObstacleError:
    with pytest.raises(ObstacleError) as caught:
        _site(*features)
    return caught.value


def test_a_self_intersecting_polygon_is_refused_with_where():
    bowtie = _feature("obstacle", [10, 30, 10, 30, 10], [-30, -10, -10, -30, -30], height_m=5.0)
    error = _refused(BARN, bowtie)
    assert error.loc == "environment.obstacles.features.1"
    assert "not a simple polygon (Self-intersection" in error.message
    assert "20.0 m east, -20.0 m north of the target" in error.message


def test_an_unclosed_polygon_is_refused_by_the_schema():
    open_ring = _feature("obstacle", [10, 30, 30, 10], [-30, -30, -10, -10], height_m=5.0)
    with pytest.raises(ScenarioError) as caught:
        check_request(
            {"payload": {"mass_kg": 0.85}, "environment": {"obstacles": _collection(open_ring)}}
        )
    assert caught.value.loc == "environment.obstacles"
    assert "features[0]: a polygon's ring must be closed" in caught.value.message


def test_an_obstacle_at_the_target_is_refused():
    roof = _feature("obstacle", [-5, 5, 5, -5, -5], [-5, -5, 5, 5, -5], height_m=8.0, name="roof")
    error = _refused(roof)
    assert "roof is at the target" in error.message and error.limit == 2.0
    close = _feature("power_line", [-50, 50], [2.5, 2.5], height_m=10.0, radius_m=1.0)
    error = _refused(close)
    assert "passes 2.5 m from the target" in error.message and error.limit == 3.0
    around = _feature("no_fly", [-9, 9, 9, -9, -9], [-9, -9, 9, 9, -9])
    assert "is at the target" in _refused(around).message


@pytest.mark.parametrize(
    "props,words",
    [
        ({"kind": "obstacle"}, "needs height_m"),
        ({"kind": "no_fly", "height_m": 4.0}, "has no height"),
        (
            {"kind": "obstacle", "height_m": 4.0, "radius_m": 1.0},
            "radius_m belongs to a power_line",
        ),
        ({"kind": "obstacle", "height_m": 900.0}, "at most 500"),
    ],
)
def test_properties_that_do_not_fit_are_refused(props, words):
    feature = {**BARN, "properties": props}
    with pytest.raises(ScenarioError) as caught:
        check_request(
            {"payload": {"mass_kg": 0.85}, "environment": {"obstacles": _collection(feature)}}
        )
    assert words in caught.value.message


def test_obstacles_without_a_target_to_put_them_about_are_refused():
    with pytest.raises(ScenarioError) as caught:
        check_request(
            {"payload": {"mass_kg": 0.85}, "environment": {"obstacles": _collection(BARN)}}
        )
    assert caught.value.loc == "target" and "WGS84" in caught.value.message


def test_a_negative_margin_is_refused_naming_it():
    collection = {**_collection(BARN), "margin_m": -1.0}
    with pytest.raises(ScenarioError) as caught:
        check_request({"payload": {"mass_kg": 0.85}, "environment": {"obstacles": collection}})
    assert "environment.obstacles.margin_m" in [e.loc for e in caught.value.errors]


RNG = np.random.default_rng(3)
POINTS = np.column_stack(
    (RNG.uniform(-90, 90, 600), RNG.uniform(-90, 90, 600), RNG.uniform(0, 30, 600))
)


@pytest.mark.parametrize("which", ["barn", "line", "school"])
def test_the_smooth_distance_is_at_most_the_exact_one_where_positive(which):
    site = _site(BARN, LINE, ZONE)
    obstacle = {"barn": site.prisms[0], "line": site.wires[0], "school": site.no_fly[0]}[which]
    exact = exact_clearance_m(obstacle, POINTS)
    smooth = np.array([smooth_clearance_m(obstacle, *p) for p in POINTS])
    positive = smooth > 0
    assert (smooth[positive] <= exact[positive] + 1e-9).all()
    assert (exact[positive] - smooth[positive]).max() < 0.5  # ln(triangles) / k at most
    assert ((exact < 0) <= (smooth <= 0)).all()  # inside is never called clear


def test_exact_distances_by_hand():
    site = _site(BARN, LINE)
    barn, line = site.prisms[0], site.wires[0]
    got = exact_clearance_m(
        barn, np.array([[0.0, -25.0, 5.0], [30.0, -25.0, 15.0], [50.0, -25.0, 16.0]])
    )
    assert got == pytest.approx([10.0, 3.0, np.hypot(10.0, 4.0)], abs=1e-6)
    inside = exact_clearance_m(barn, np.array([[35.0, -15.0, 2.0]]))
    assert inside == pytest.approx([-5.0], abs=1e-6)  # 5 m from the inner corner's edges
    assert exact_clearance_m(line, np.array([[0.0, 35.0, 25.0]])) == pytest.approx([8.0], abs=1e-6)


@settings(max_examples=30)
@given(st.floats(-80, 80), st.floats(-80, 80), st.floats(0, 40))
def test_the_smooth_distance_is_differentiable_everywhere(east, north, up):
    site = _site(BARN, LINE)
    x = ca.SX.sym("x", 3)
    for obstacle in (site.prisms[0], site.wires[0]):
        d = smooth_clearance_m(obstacle, x[0], x[1], x[2])
        gradient = ca.Function("g", [x], [ca.jacobian(d, x)])([east, north, up])
        assert np.isfinite(np.asarray(gradient)).all()
