"""Label layout (viewer.geometry.labels): projection by a camera, boxes that never overlap."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from viewer.geometry import labels
from viewer.geometry.labels import Label, box, layout, looking, overlaps, project, text_size

CAMERA = looking([-60.0, -70.0, 40.0], [0.0, 0.0, 5.0], math.radians(50), 1200.0, 900.0)


def test_the_camera_projects_its_look_at_point_to_the_image_centre_with_y_down():
    at, depth = project(CAMERA, [[0.0, 0.0, 5.0], [0.0, 0.0, 15.0]])
    np.testing.assert_allclose(at[0], [600.0, 450.0], atol=1e-9)
    assert at[1][1] < 450.0, "higher in the world is higher on the screen (smaller y)"
    distance = math.dist([-60.0, -70.0, 40.0], [0.0, 0.0, 5.0])
    assert depth[0] == pytest.approx(distance)
    # A point the vertical half-angle above the axis lands on the image's top edge.
    forward = np.array([60.0, 70.0, -35.0]) / distance
    up = np.cross(np.cross(forward, [0, 0, 1]), forward)
    up /= np.linalg.norm(up)
    edge = np.array([0.0, 0.0, 5.0]) + distance * math.tan(math.radians(25)) * up
    assert project(CAMERA, [edge])[0][0][1] == pytest.approx(0.0, abs=1e-6)
    assert labels.rotation(CAMERA.wxyz) @ [0, 0, 1] == pytest.approx(forward)


def test_a_box_hangs_on_the_side_its_anchor_names():
    size = (40.0, 20.0)
    assert box((100, 100), size, "bottom-center") == (80.0, 80.0, 120.0, 100.0)
    assert box((100, 100), size, "top-center") == (80.0, 100.0, 120.0, 120.0)
    assert box((100, 100), size, "center-left") == (100.0, 90.0, 140.0, 110.0)
    assert box((100, 100), size, "center-right") == (60.0, 90.0, 100.0, 110.0)
    width, height = text_size("abort gate", 1.0)
    assert width > 10 * 12 * 0.5 and height > 12


points = st.tuples(st.floats(-30, 30), st.floats(-30, 30), st.floats(0, 25))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(points, st.text("abcdefgh 0123", min_size=1, max_size=24)), max_size=14))
def test_laid_out_labels_never_overlap_and_stay_on_screen(placed):
    given_labels = [
        Label(f"/l{k}", text, np.array(p), priority=float(k % 5))
        for k, (p, text) in enumerate(placed)
    ]
    chosen = layout(CAMERA, given_labels)
    assert set(chosen) == {label.name for label in given_labels}
    at, _ = project(CAMERA, np.array([label.position_m for label in given_labels]).reshape(-1, 3))
    boxes = [
        box(at[k], text_size(label.text, label.font_scale), chosen[label.name])
        for k, label in enumerate(given_labels)
        if chosen[label.name] is not None
    ]
    for i, a in enumerate(boxes):
        assert a[0] >= 0 and a[1] >= 0 and a[2] <= CAMERA.width_px and a[3] <= CAMERA.height_px
        for b in boxes[i + 1 :]:
            assert not overlaps(a, b, gap_px=0.0)


def test_of_two_colliding_labels_the_lower_ranked_moves_or_hides():
    release = Label("/release", "release 6.2 m", np.array([0.0, 0.0, 5.0]), priority=80.0)
    same = Label("/grid", "N 60", np.array([0.0, 0.0, 5.0]), priority=10.0)
    chosen = layout(CAMERA, [same, release])
    assert chosen == {"/release": "bottom-center", "/grid": None}  # no room left beside it
    near = Label("/grid", "N 60", np.array([0.0, 0.0, 4.0]), priority=10.0)
    chosen = layout(CAMERA, [near, release])
    assert chosen["/release"] == "bottom-center" and chosen["/grid"] == "top-center"
