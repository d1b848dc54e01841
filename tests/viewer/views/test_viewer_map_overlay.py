"""The on-screen north arrow and scale bar (viewer.views.map_overlay)."""

import math

import pytest

from viewer.views.map_overlay import MapOverlay, metres_per_pixel, scale_bar, view_bearing_deg


@pytest.mark.parametrize(
    ("position", "bearing"),
    [((0, -10, 5), 0.0), ((-10, 0, 5), 90.0), ((0, 10, 5), 180.0), ((10, 0, 5), 270.0)],
)
def test_the_view_bearing_is_where_the_camera_looks(position, bearing):
    assert view_bearing_deg(position, (0, 0, 0)) == pytest.approx(bearing)


def test_straight_down_is_north_up():
    assert view_bearing_deg((0, 0, 50), (0, 0, 0)) == 0.0


def test_the_scale_bar_is_a_round_length_that_fits():
    m_per_px = metres_per_pixel(100.0, math.radians(50), 1000)
    length, px = scale_bar(m_per_px, max_px=120)
    assert length in (1.0, 2.0, 5.0, 10.0, 20.0, 50.0)
    assert px <= 120 and px > 120 / 2.5
    assert px * m_per_px == pytest.approx(length)


def test_the_overlay_turns_with_the_camera(viser_server):
    overlay = MapOverlay(viser_server)
    overlay.show((-10, 0, 5), (0, 0, 0), math.radians(50), 1000)
    assert 'data-bearing="90"' in overlay.html.content
    assert "rotate(-90.0)" in overlay.html.content and "firedrop-scale" in overlay.html.content
