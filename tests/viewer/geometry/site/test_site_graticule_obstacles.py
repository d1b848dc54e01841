"""The WGS84 graticule against pyproj's own geodesy, obstacle meshes against their
measures, and the path's profile over a known ground."""

from __future__ import annotations

import math

import numpy as np
import pyproj
import pytest

from viewer.geometry.site.graticule import GeoOrigin, graticule, graticule_step
from viewer.geometry.site.ground import Ground
from viewer.geometry.site.obstacles import cap, prism, tube, walls
from viewer.geometry.site.profile import clearance_band, profile_of

ORIGIN = GeoOrigin(37.2, -112.98, 1500.0)  # Zion, as tests/data/dem


def hill(half: float = 600.0, step: float = 20.0) -> Ground:
    ticks = np.arange(-half, half + step / 2, step)
    e, n = np.meshgrid(ticks, ticks, indexing="ij")
    return Ground(ticks, ticks, 30.0 * np.exp(-(e**2 + n**2) / 300.0**2))


def enu_to_geodetic_by_pyproj(points: np.ndarray, origin: GeoOrigin) -> np.ndarray:
    """ENU -> ECEF by the rotation at the origin, then ECEF -> WGS84 by pyproj (not pymap3d)."""
    to_ecef = pyproj.Transformer.from_crs("EPSG:4979", "EPSG:4978", always_xy=True)
    to_geo = pyproj.Transformer.from_crs("EPSG:4978", "EPSG:4979", always_xy=True)
    x0 = np.array(to_ecef.transform(origin.lon_deg, origin.lat_deg, origin.h_ellipsoid_m))
    lat, lon = math.radians(origin.lat_deg), math.radians(origin.lon_deg)
    east = np.array([-math.sin(lon), math.cos(lon), 0.0])
    north = np.array(
        [-math.sin(lat) * math.cos(lon), -math.sin(lat) * math.sin(lon), math.cos(lat)]
    )
    up = np.array([math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat)])
    ecef = x0 + points[:, :1] * east + points[:, 1:2] * north + points[:, 2:3] * up
    lon_deg, lat_deg, _ = to_geo.transform(ecef[:, 0], ecef[:, 1], ecef[:, 2])
    return np.column_stack([lat_deg, lon_deg])


def test_graticule_lines_hold_their_latitude_or_longitude_as_pyproj_computes_it():
    lift = 0.5
    lines = graticule(hill(), ORIGIN, lift_m=lift)
    lats = [line for line in lines if line.axis == "lat"]
    lons = [line for line in lines if line.axis == "lon"]
    assert 2 <= len(lats) <= 7 and 2 <= len(lons) <= 7
    for line in lines:
        points = line.segments.reshape(-1, 3)
        # Each point stands lift_m above the ground under it ...
        assert np.allclose(points[:, 2], hill().height(points[:, 0], points[:, 1]) + lift)
        # ... at the line's latitude or longitude, taken on the ellipsoid at the origin's
        # height (the ENU point's up is its height above that tangent plane's foot).
        flat = points.copy()
        flat[:, 2] = 0.0
        e, n = flat[:, 0], flat[:, 1]
        flat[:, 2] = -(e**2 + n**2) / (2 * 6_371_000.0)  # the ellipsoid below the plane
        geo = enu_to_geodetic_by_pyproj(flat, ORIGIN)
        column = 0 if line.axis == "lat" else 1
        assert np.allclose(geo[:, column], line.value_deg, atol=2e-7), line.label
    step = graticule_step(lats[-1].value_deg - lats[0].value_deg)
    assert all(
        math.isclose(v / step, round(v / step), abs_tol=1e-6)
        for v in (line.value_deg for line in lats)
    )
    assert lats[0].label.endswith("N") and lons[0].label.endswith("W")


def test_a_concave_prisms_cap_keeps_its_notch_and_the_prism_encloses_its_volume():
    ell = [(0, 0), (10, 0), (10, 4), (4, 4), (4, 10), (0, 10), (0, 0)]  # area 64
    vertices, faces = cap(ell, 7.0)
    tri = vertices[faces]
    u, v = tri[:, 1, :2] - tri[:, 0, :2], tri[:, 2, :2] - tri[:, 0, :2]
    areas = 0.5 * (u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0])
    assert (areas > 0).all() and areas.sum() == pytest.approx(64.0)
    assert np.allclose(vertices[:, 2], 7.0)
    # A closed prism's signed volume (divergence theorem) is area x height, which only
    # holds if the walls face out: a clockwise ring is turned counter-clockwise first.
    vertices, faces = prism(ell[::-1], base_m=-2.0, top_m=7.0)
    bottom_v, bottom_f = cap(ell, -2.0)
    closed_v = np.concatenate([vertices, bottom_v])
    closed_f = np.concatenate([faces, bottom_f[:, ::-1] + len(vertices)])
    t = closed_v[closed_f]
    volume = np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2])).sum() / 6.0
    assert volume == pytest.approx(64.0 * 9.0)
    wall_v, wall_f = walls(ell, 0.0, 3.0)
    assert len(wall_f) == 2 * 6 and set(wall_v[:, 2]) == {0.0, 3.0}


def test_a_wire_tube_stands_its_radius_from_the_wire():
    wire = np.array([[0.0, 0.0, 10.0], [50.0, 0.0, 12.0], [80.0, 30.0, 12.0]])
    vertices, faces = tube(wire, 1.5, sides=8)
    assert vertices.shape == (3 * 8, 3) and faces.shape == (2 * 2 * 8, 3)
    ring = vertices[:8] - wire[0]
    assert np.allclose(np.linalg.norm(ring, axis=1), 1.5)
    assert np.allclose(ring @ (wire[1] - wire[0]) / np.linalg.norm(wire[1] - wire[0]), 0.0)


def test_the_profile_and_band_follow_the_ground_under_the_path():
    ground = hill()
    s = np.linspace(-400.0, 0.0, 41)
    path = np.column_stack([s, np.zeros_like(s), np.linspace(60.0, 20.0, 41)])
    prof = profile_of(path, ground, min_clearance_m=5.0)
    assert prof.distance_m[-1] == pytest.approx(400.0)
    under = 30.0 * np.exp(-(s**2) / 300.0**2)
    assert np.allclose(prof.ground_m, under, atol=0.5)  # bilinear on a 20 m grid
    assert np.allclose(prof.clearance_m, path[:, 2] - prof.ground_m)
    at, least = prof.least()
    assert at == pytest.approx(400.0) and least == pytest.approx(20.0 - 30.0, abs=0.5)
    floor, vertices, faces, below = clearance_band(path, ground, 5.0)
    assert np.allclose(floor[:, 2], prof.floor_m)
    assert below[-1] and not below[0]  # 20 m over a 30 m hill top: under its floor
    assert vertices.shape == (82, 3) and faces.max() == 81
