"""The label board (viewer.views.labels) and the vehicle's size on screen."""

from __future__ import annotations

import math
import threading

import numpy as np
import pytest

from viewer.geometry import animation
from viewer.geometry.labels import looking, metres_per_px
from viewer.views.labels import LabelBoard
from viewer.views.vehicle import SCREEN_SPAN_PX, VehicleView

CAMERA = looking([-60.0, -70.0, 40.0], [0.0, 0.0, 5.0], math.radians(50), 1200.0, 900.0)


def test_the_board_hides_the_lower_ranked_of_two_labels_on_one_point(viser_server):
    board = LabelBoard(viser_server)
    viser_server.scene.add_frame("/plans/plan1", position=(0.0, 0.0, 5.0))
    board.move_frame("/plans/plan1", (0.0, 0.0, 5.0))
    release = board.add(
        "/plans/plan1/release_label", "release 6.2 m", (0, 0, 0), "release", frame="/plans/plan1"
    )
    grid = board.add("/site/grid_labels/0", "N 60", (0, 0, 5.0), "grid")
    seen = []
    board.follow(seen.append)
    board._camera = CAMERA
    board.relayout()
    assert release.visible and not grid.visible
    assert seen == [CAMERA] and board.layouts == 1
    # Apart again (the frame moved), both show.
    board.move_frame("/plans/plan1", (20.0, 0.0, 5.0))
    board.relayout()
    assert release.visible and grid.visible
    board.drop("/plans/plan1")
    assert [label.name for label in board.labels()] == ["/site/grid_labels/0"]


def test_a_hidden_parent_takes_its_labels_out_of_the_layout(viser_server):
    board = LabelBoard(viser_server)
    ghost = viser_server.scene.add_frame("/safety/conventional")
    board.add("/safety/conventional/label", "conventional drop", (0, 0, 5.0), "conventional")
    ghost.visible = False
    assert board.labels() == []


def test_the_vehicle_is_drawn_a_constant_width_on_screen(viser_server):
    vehicle = VehicleView(viser_server, threading.RLock())
    vehicle.fit_to(CAMERA)
    at = np.asarray(vehicle.vehicle.position) + np.asarray(vehicle.frame.position)
    span_px = vehicle.scale * animation.MODEL_SPAN_M / metres_per_px(CAMERA, at)
    assert span_px == pytest.approx(SCREEN_SPAN_PX, rel=1e-6)
    assert all(part.scale == vehicle.scale for part in vehicle.parts)
    far = looking([-600.0, -700.0, 400.0], [0.0, 0.0, 5.0], math.radians(50), 1200.0, 900.0)
    vehicle.fit_to(far)
    assert vehicle.scale == 25.0  # capped: never so large it hides the manoeuvre
