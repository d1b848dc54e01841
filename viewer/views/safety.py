"""The inspected plan's safety in the scene, under ``/safety`` in a frame at the target.

The stuck-payload branch (``failsafe_trajectory``) in its own style, a beaded
line in teal when the re-flight survives it and crimson when it crashes,
labelled at its lowest point; the fire zone's plume as a translucent
cylinder; and the conventional drop as a thin translucent ghost beside the
plan. The geometry is :mod:`viewer.geometry.safety`'s; the two view toggles
(*Show conventional drop*, *Show fire plume*) sit in the Safety folder.
"""

from __future__ import annotations

import numpy as np
import viser

import schemas
from viewer.geometry import manoeuvre, safety, terrain
from viewer.geometry.safety import CONVENTIONAL_COLOR, PLUME_COLOR, FailsafeBranch
from viewer.geometry.terrain import FloatArray
from viewer.views.labels import LabelBoard

ROOT = "/safety"
PLUME_OPACITY = 0.15
"""See-through enough that the dive behind and inside it stays readable."""
GHOST_OPACITY = 0.35


class SafetyView:
    """The view toggles of the Safety folder, and ``/safety`` in the scene."""

    def __init__(self, server: viser.ViserServer, board: LabelBoard | None = None) -> None:
        self._server = server
        self._scene = server.scene
        self._board = board or LabelBoard(server)
        gui = server.gui
        self.show_conventional = gui.add_checkbox(
            "Show conventional drop",
            initial_value=True,
            hint="The drop inside the safe envelope (v <= v_nd) as a ghost beside the plan",
        )
        self.show_plume = gui.add_checkbox(
            "Show fire plume",
            initial_value=True,
            hint="The fire zone's cylinder up to the plume height, as the plan's exposure used it",
        )
        self.show_conventional.on_update(lambda _: self._set_visible("conventional"))
        self.show_plume.on_update(lambda _: self._set_visible("zone"))

    def show(self, plan: schemas.Plan, target: FloatArray) -> None:
        """Draw the safety of ``plan`` (the inspected one) at ``target``."""
        with self._server.atomic():
            self._scene.remove_by_name(ROOT)
            self._board.drop(ROOT)
            self._scene.add_frame(ROOT, show_axes=False, position=target)
            self._board.move_frame(ROOT, target)
            branch = safety.failsafe_branch(plan)
            if branch is not None:
                self._draw_branch(branch)
            self._draw_zone(plan)
            self._draw_conventional(plan)

    def move_to(self, target: FloatArray) -> None:
        handle = self._scene.get_handle_by_name(ROOT)
        if handle is not None:
            handle.position = target
            self._board.move_frame(ROOT, target)

    def _draw_branch(self, branch: FailsafeBranch) -> None:
        self._scene.add_line_segments(
            f"{ROOT}/failsafe",
            manoeuvre.polyline_segments(branch.points_m),
            branch.color,
            thickness=3.0,
            thickness_units="screen",
        )
        self._scene.add_point_cloud(
            f"{ROOT}/failsafe_beads",
            points=branch.beads_m,
            colors=branch.color,
            point_size=0.35,
            point_shape="circle",
        )
        self._scene.add_icosphere(
            f"{ROOT}/failsafe_lowest",
            radius=0.45,
            color=branch.color,
            position=branch.lowest_m,
            subdivisions=2,
        )
        self._board.add(
            f"{ROOT}/failsafe_label",
            branch.label,
            branch.lowest_m - [0.0, 0.0, 0.8],
            "failsafe",
            anchor="top-center",
            frame=ROOT,
        )

    def _draw_zone(self, plan: schemas.Plan) -> None:
        plume = safety.plume_mesh(plan)
        if plume is None:
            return
        (vertices, faces), radius, height = plume
        self._scene.add_frame(f"{ROOT}/zone", show_axes=False, visible=bool(self.show_plume.value))
        self._scene.add_mesh_simple(
            f"{ROOT}/zone/plume",
            vertices,
            faces,
            color=PLUME_COLOR,
            opacity=PLUME_OPACITY,
            side="double",
            cast_shadow=False,
            receive_shadow=False,
        )
        r = manoeuvre.plan_gradient(plan)
        for name, lift in (("rim_foot", 0.08), ("rim_top", height)):
            self._scene.add_line_segments(
                f"{ROOT}/zone/{name}",
                terrain.ring(r, (0.0, 0.0), radius, lift_m=lift),
                PLUME_COLOR,
                thickness=1.5 if lift == height else 3.0,
                thickness_units="screen",
            )

    def _draw_conventional(self, plan: schemas.Plan) -> None:
        path = safety.conventional_path(plan)
        if path is None:
            return
        self._scene.add_frame(
            f"{ROOT}/conventional", show_axes=False, visible=bool(self.show_conventional.value)
        )
        vertices, faces = safety.ribbon_cross(path)
        self._scene.add_mesh_simple(
            f"{ROOT}/conventional/ghost",
            vertices,
            faces,
            color=CONVENTIONAL_COLOR,
            opacity=GHOST_OPACITY,
            side="double",
            cast_shadow=False,
            receive_shadow=False,
        )
        release = safety.conventional_release(plan)
        if release is not None:
            self._scene.add_icosphere(
                f"{ROOT}/conventional/release",
                radius=0.3,
                color=CONVENTIONAL_COLOR,
                position=release,
                opacity=GHOST_OPACITY + 0.2,
                subdivisions=2,
            )
            self._board.add(
                f"{ROOT}/conventional/label",
                "conventional drop",
                release + np.array([0.0, 0.0, 0.6]),
                "conventional",
                font_screen_scale=0.8,
                frame=ROOT,
            )

    def _set_visible(self, part: str) -> None:
        toggle = self.show_conventional if part == "conventional" else self.show_plume
        handle = self._scene.get_handle_by_name(f"{ROOT}/{part}")
        if handle is not None:
            handle.visible = bool(toggle.value)
