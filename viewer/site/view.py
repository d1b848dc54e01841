"""A real site in the scene: the DEM under ``/site/dem``, its obstacles under ``/site/obstacles``.

The ground is a hillshaded mesh (vertex colours, :mod:`viewer.geometry.site.mesh`) with
brown contours at a round interval and the WGS84 graticule in blue, labelled along its
edges; each obstacle is a prism, a wire's tube or a no-fly wall, labelled with its name
and, once a plan carries ``plan.obstacles``, its least clearance (amber when it binds).
The inspected plan's clearance floor (``h_min`` above the real ground under its path)
is a translucent curtain under the path, red where the path is below it.
"""

from __future__ import annotations

import numpy as np
import trimesh
import viser

import schemas
from viewer.geometry.site import contours, mesh, obstacles, profile
from viewer.geometry.site.graticule import graticule
from viewer.geometry.site.ground import FloatArray, Ground
from viewer.site.features import Placed
from viewer.site.session import SiteGround
from viewer.views.labels import LabelBoard

DEM = "/site/dem"
OBSTACLES = "/site/obstacles"
CONTOUR_COLOR = (120, 70, 30)
GRATICULE_COLOR = (40, 90, 200)
PRISM_COLOR = (70, 100, 60)
BINDING_COLOR = (230, 150, 20)
WIRE_COLOR = (40, 40, 40)
NO_FLY_COLOR = (220, 30, 30)
NO_FLY_CEILING_M = 120.0
"""How far above the highest ground a no-fly wall is drawn (the zone has no top)."""
BAND_COLOR = (60, 120, 220)
BAND_BELOW_COLOR = (220, 40, 40)


class DemView:
    """Draws a site's DEM, its obstacles and a plan's clearance floor over it."""

    def __init__(self, server: viser.ViserServer, board: LabelBoard) -> None:
        self._server = server
        self._board = board
        self.ground: Ground | None = None

    def show(self, site: SiteGround) -> None:
        """The ground of ``site``: mesh, contours, graticule."""
        scene = self._server.scene
        self.ground = ground = site.ground
        vertices, faces = mesh.mesh_of(ground)
        shaded = trimesh.Trimesh(
            vertices, faces, vertex_colors=mesh.vertex_colors(ground), process=False
        )
        with self._server.atomic():
            scene.add_mesh_trimesh(f"{DEM}/mesh", shaded, cast_shadow=False, receive_shadow=False)
            self._draw_contours(ground)
            self._draw_graticule(site)
        self._board.relayout()

    def _draw_contours(self, ground: Ground) -> None:
        relief = float(np.nanmax(ground.heights_m) - np.nanmin(ground.heights_m))
        interval = contours.contour_interval(max(relief, 1.0))
        segments = [
            contours.contour_segments(ground, level, lift_m=0.3)
            for level in contours.contour_levels(ground, interval)
        ]
        segments = [s for s in segments if len(s)]
        self._server.scene.remove_by_name(f"{DEM}/contours")
        if segments:
            self._server.scene.add_line_segments(
                f"{DEM}/contours",
                np.concatenate(segments),
                CONTOUR_COLOR,
                thickness=1.2,
                thickness_units="screen",
            )

    def _draw_graticule(self, site: SiteGround) -> None:
        scene = self._server.scene
        scene.remove_by_name(f"{DEM}/graticule_labels")
        self._board.drop(f"{DEM}/graticule_labels")
        lines = graticule(site.ground, site.origin)
        if not lines:
            scene.remove_by_name(f"{DEM}/graticule")
            return
        scene.add_line_segments(
            f"{DEM}/graticule",
            np.concatenate([line.segments for line in lines]),
            GRATICULE_COLOR,
            thickness=1.5,
            thickness_units="screen",
        )
        for k, line in enumerate(lines):
            self._board.add(
                f"{DEM}/graticule_labels/{k}",
                line.label,
                line.segments[0, 0] + [0.0, 0.0, 1.0],
                "graticule",
                font_screen_scale=0.8,
            )

    def hide(self) -> None:
        """Back to the plane: no DEM, no obstacles, no floor."""
        for name in (DEM, OBSTACLES):
            self._server.scene.remove_by_name(name)
            self._board.drop(name)
        self.ground = None

    def show_obstacles(
        self, found: Placed | None, clearances: list[schemas.ObstacleClearance] | None
    ) -> None:
        """Every obstacle, labelled; with a plan's clearances, each one's figure."""
        scene = self._server.scene
        scene.remove_by_name(OBSTACLES)
        self._board.drop(OBSTACLES)
        if found is None or self.ground is None:
            return
        by_name = {c.name: c for c in clearances or []}
        low, high = float(np.nanmin(self.ground.heights_m)), float(np.nanmax(self.ground.heights_m))
        for k, item in enumerate(found.prisms):
            ring = item.ring
            vertices, faces = obstacles.prism(ring, low - 2.0, item.top_m)
            color = _color(by_name.get(item.name), PRISM_COLOR)
            scene.add_mesh_simple(
                f"{OBSTACLES}/prism{k}",
                vertices,
                faces,
                color=color,
                opacity=0.85,
                side="double",
                cast_shadow=False,
            )
            self._label(
                f"prism{k}",
                item.name,
                by_name.get(item.name),
                [*ring.mean(axis=0), item.top_m + 1.0],
            )
        for k, wire in enumerate(found.wires):
            vertices, faces = obstacles.tube(wire.points_m, wire.radius_m)
            color = _color(by_name.get(wire.name), WIRE_COLOR)
            scene.add_mesh_simple(
                f"{OBSTACLES}/wire{k}",
                vertices,
                faces,
                color=color,
                opacity=0.35,
                side="double",
                cast_shadow=False,
            )
            p = wire.points_m
            scene.add_line_segments(
                f"{OBSTACLES}/wire{k}_line",
                np.stack([p[:-1], p[1:]], 1),
                WIRE_COLOR,
                thickness=2.0,
                thickness_units="screen",
            )
            self._label(
                f"wire{k}",
                wire.name,
                by_name.get(wire.name),
                p[len(p) // 2] + [0.0, 0.0, wire.radius_m + 1.0],
            )
        for k, zone in enumerate(found.no_fly):
            ring = zone.ring
            vertices, faces = obstacles.walls(ring, low - 2.0, high + NO_FLY_CEILING_M)
            scene.add_mesh_simple(
                f"{OBSTACLES}/no_fly{k}",
                vertices,
                faces,
                color=NO_FLY_COLOR,
                opacity=0.25,
                side="double",
                cast_shadow=False,
            )
            self._label(
                f"no_fly{k}",
                f"no-fly: {zone.name}",
                by_name.get(zone.name),
                [*ring[0], high + NO_FLY_CEILING_M],
            )
        # The new labels laid out with the rest now, not at the next camera move.
        self._board.relayout()

    def _label(
        self, key: str, name: str, clearance: schemas.ObstacleClearance | None, at: object
    ) -> None:
        text = name
        if clearance is not None:
            text += f": {clearance.least_clearance_m:.1f} m clear"
            text += " (binds)" if clearance.binds else ""
        self._board.add(
            f"{OBSTACLES}/labels/{key}", text, np.asarray(at, dtype=np.float64), "obstacle"
        )

    def show_band(self, path_m: FloatArray | None, min_clearance_m: float) -> None:
        """The inspected plan's clearance floor over the DEM (module docstring)."""
        scene = self._server.scene
        if path_m is None or self.ground is None or len(path_m) < 2:
            scene.remove_by_name(f"{DEM}/band")
            return
        floor, vertices, faces, below = profile.clearance_band(path_m, self.ground, min_clearance_m)
        color = BAND_BELOW_COLOR if below.any() else BAND_COLOR
        scene.add_mesh_simple(
            f"{DEM}/band/curtain",
            vertices,
            faces,
            color=color,
            opacity=0.25,
            side="double",
            cast_shadow=False,
        )
        scene.add_line_segments(
            f"{DEM}/band/floor",
            np.stack([floor[:-1], floor[1:]], 1),
            color,
            thickness=2.0,
            thickness_units="screen",
        )


def _color(
    clearance: schemas.ObstacleClearance | None, plain: tuple[int, int, int]
) -> tuple[int, int, int]:
    return BINDING_COLOR if clearance is not None and clearance.binds else plain
