"""viewer.views.site: the site is redrawn part by part, and plans follow the target."""

from __future__ import annotations

import dataclasses

import numpy as np

from viewer.geometry import terrain
from viewer.panels.controls import ControlValues
from viewer.views.site import SiteView, target_point


def test_the_target_point_lies_on_the_terrain():
    v = ControlValues(target_east_m=10.0, target_north_m=-4.0, grade_percent=20.0)
    point = target_point(v)
    np.testing.assert_allclose(point[:2], [10.0, -4.0])
    r = terrain.gradient(20.0, 0.0)
    assert point[2] == terrain.height(r, point[:2])


def test_a_wind_change_redraws_the_wind_alone(viser_server):
    moved: list[np.ndarray] = []
    site = SiteView(viser_server, on_target_moved=moved.append)
    v = ControlValues(wind_speed_mps=3.0)
    site.draw(v)
    ground = viser_server.scene.get_handle_by_name("/site/terrain")
    wind = viser_server.scene.get_handle_by_name("/site/wind")
    assert ground is not None and wind is not None and len(moved) == 1
    site.draw(dataclasses.replace(v, wind_speed_mps=5.0))
    assert viser_server.scene.get_handle_by_name("/site/terrain") is ground
    assert viser_server.scene.get_handle_by_name("/site/wind") is not wind
    assert len(moved) == 1  # The target did not move.


def test_calm_air_and_level_ground_have_no_arrows(viser_server):
    site = SiteView(viser_server, on_target_moved=lambda target: None)
    site.draw(ControlValues(wind_speed_mps=3.0, grade_percent=20.0))
    site.draw(ControlValues(wind_speed_mps=0.0, grade_percent=0.0))
    for name in ("/site/wind", "/site/wind_label", "/site/uphill", "/site/uphill_label"):
        assert viser_server.scene.get_handle_by_name(name) is None, name


def test_moving_the_target_tells_where_it_stands(viser_server):
    moved: list[np.ndarray] = []
    site = SiteView(viser_server, on_target_moved=moved.append)
    v = ControlValues(grade_percent=30.0, uphill_deg=90.0)
    site.draw(v)
    moved_to = dataclasses.replace(v, target_east_m=8.0)
    site.draw(moved_to)
    np.testing.assert_allclose(moved[-1], target_point(moved_to))


def test_the_compass_letters_stand_clear_of_the_wind_label(viser_server):
    import numpy as np

    from viewer.panels.controls import ControlValues
    from viewer.views.site import SiteView

    site = SiteView(viser_server, on_target_moved=lambda target: None)
    site.draw(ControlValues(wind_speed_mps=15.0, wind_from_deg=0.0, grade_percent=30.0))
    scene = viser_server.scene
    wind = np.asarray(scene.get_handle_by_name("/site/wind_label").position)
    north = np.asarray(scene.get_handle_by_name("/site/compass/N").position)
    assert np.linalg.norm(wind - north) > 20.0
    assert scene.get_handle_by_name("/site/contours/lines") is not None
    assert scene.get_handle_by_name("/site/grid_labels/0") is not None
