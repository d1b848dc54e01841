"""``/sortie`` in the scene: the fire line on the terrain, the drops numbered and coloured by
status, the bases, and each vehicle's route in its own colour.

The geometry is :func:`viewer.geometry.sortie.sortie_geometry`, in the site frame; it is
drawn again whenever the site origin moves (opening a drop puts the site at its target).
Labels go through the :class:`viewer.views.labels.LabelBoard`, ranked below the plan's.
"""

from __future__ import annotations

import numpy as np
import viser

import schemas
from viewer.geometry import sortie as geometry
from viewer.geometry.sortie import SiteOrigin, SortieGeometry
from viewer.geometry.terrain import FloatArray, gradient
from viewer.views.labels import LabelBoard

ROOT = "/sortie"
GROUND_COLOR = (196, 186, 160)
"""The ground under the sortie: the site's terrain colour, so the line reads on it."""
MARKER_RADIUS_M = 1.2
"""A drop's marker: seen from the whole sortie's camera, small beside the plan of one drop
(whose target it marks) when that drop is opened."""
LIFT_M = 0.3
"""Lines and markers stand this far above the terrain so the ground does not hide them."""


class SortieView:
    """Draws one sortie; :meth:`draw` replaces what was drawn."""

    def __init__(self, server: viser.ViserServer, board: LabelBoard) -> None:
        self._server = server
        self._scene = server.scene
        self._board = board
        self.geometry: SortieGeometry | None = None
        self.visible = True

    def draw(
        self,
        sortie: schemas.Sortie,
        plans: dict[str, schemas.Plan],
        site: SiteOrigin,
    ) -> SortieGeometry:
        """The sortie in the site frame about ``site`` (a point on the sortie's terrain
        plane: its origin, or a drop's target)."""
        shape = geometry.sortie_geometry(sortie, plans, site)
        terrain = sortie.request.environment.terrain
        r = gradient(terrain.grade_percent, terrain.uphill_bearing_deg)
        lift = np.array([0.0, 0.0, LIFT_M])
        with self._server.atomic():
            self.clear()
            self._scene.add_frame(ROOT, show_axes=False, visible=self.visible)
            vertices, faces = geometry.ground_patch(shape, r)
            self._scene.add_mesh_simple(
                f"{ROOT}/ground", vertices, faces, color=GROUND_COLOR, opacity=0.55
            )
            self._scene.add_line_segments(
                f"{ROOT}/fire_line",
                geometry.polyline_segments(shape.line_m + lift),
                geometry.LINE_COLOR,
                thickness=6.0,
                thickness_units="screen",
            )
            for route in shape.routes:
                if len(route.segments):
                    self._scene.add_line_segments(
                        f"{ROOT}/routes/{route.vehicle}",
                        route.segments + lift,
                        route.color,
                        thickness=2.5,
                        thickness_units="screen",
                    )
            self._draw_drops(shape, lift)
            self._draw_bases(shape, lift)
        self.geometry = shape
        self._board.relayout()
        return shape

    def _draw_drops(self, shape: SortieGeometry, lift: FloatArray) -> None:
        for drop in shape.drops:
            name = f"{ROOT}/drops/drop{drop.index}"
            self._scene.add_icosphere(
                f"{name}/marker",
                radius=MARKER_RADIUS_M if drop.planned else 1.4 * MARKER_RADIUS_M,
                color=drop.color,
                position=tuple(drop.position_m + lift),
            )
            self._board.add(
                f"{name}/label",
                drop.label,
                drop.position_m + lift + np.array([0.0, 0.0, 2.0 * MARKER_RADIUS_M]),
                "sortie_drop" if drop.planned else "sortie_unplanned",
            )

    def _draw_bases(self, shape: SortieGeometry, lift: FloatArray) -> None:
        for k, (names, point) in enumerate(shape.bases):
            name = f"{ROOT}/bases/base{k}"
            self._scene.add_box(
                f"{name}/marker",
                color=geometry.BASE_COLOR,
                dimensions=(5.0, 5.0, 1.0),
                position=tuple(point + lift),
            )
            self._board.add(f"{name}/label", f"base: {names}", point + 3 * lift, "sortie_base")

    def set_visible(self, visible: bool) -> None:
        """Show or hide the whole sortie (its labels follow)."""
        self.visible = visible
        handle = self._scene.get_handle_by_name(ROOT)
        if handle is not None:
            handle.visible = visible
        self._board.relayout()

    def frame(self) -> None:
        """Point the initial camera and every client's at the whole sortie."""
        if self.geometry is None:
            return
        position, look_at = geometry.overview(self.geometry)
        self._server.initial_camera.position = tuple(position)
        self._server.initial_camera.look_at = tuple(look_at)
        for client in self._server.get_clients().values():
            with client.atomic():
                client.camera.position = position
                client.camera.look_at = look_at

    def clear(self) -> None:
        """Take the sortie off the scene."""
        self._board.drop(ROOT)
        self._scene.remove_by_name(ROOT)
        self.geometry = None
