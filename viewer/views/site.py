"""The site in the scene, under ``/site``: terrain, grid, compass, target, fire ring, wind.

The fire ring is the radius the operator set; with the default radius (from the
footprint, the service's) the plan's plume shows the zone (:mod:`viewer.views.safety`).

A slider sends a stream of updates; re-sending the terrain mesh for each wind
step would keep a software renderer busy for nothing, so each part is redrawn
only when an input it depends on changed.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import viser

from viewer.geometry import terrain, wind
from viewer.geometry.terrain import FloatArray
from viewer.panels.controls import ControlValues
from viewer.views.labels import LabelBoard

TARGET_COLOR = (235, 80, 20)
CONTOUR_COLOR = (150, 90, 40)
"""Brown, as the contours of a topographic map."""
TARGET_POLE_M = 5.0
"""The target's pole: above the vehicle's span at the release's distance."""
COMPASS_OUTSIDE_M = 6.0
"""How far beyond the terrain's edge the compass letters stand."""

SITE_FIELDS = frozenset(
    {
        "target_east_m",
        "target_north_m",
        "grade_percent",
        "uphill_deg",
        "fire_radius_m",
        "fire_radius_auto",
        "wind_speed_mps",
        "wind_from_deg",
        "start_distance_m",
    }
)
"""Fields that move the picture of the site (not the plan) when they change."""


def site_gradient(v: ControlValues) -> FloatArray:
    """The terrain gradient r of the controls' slope."""
    return terrain.gradient(v.grade_percent, v.uphill_deg)


def target_point(v: ControlValues) -> FloatArray:
    """The target on the terrain, in the site frame: where every plan frame sits."""
    return terrain.on_terrain(site_gradient(v), [v.target_east_m, v.target_north_m])


class SiteView:
    """Draws the site and tells ``on_target_moved`` where the target now stands."""

    def __init__(
        self,
        server: viser.ViserServer,
        on_target_moved: Callable[[FloatArray], None],
        board: LabelBoard | None = None,
    ) -> None:
        self._server = server
        self._board = board or LabelBoard(server)
        self._on_target_moved = on_target_moved
        self._drawn: dict[str, tuple[object, ...]] = {}
        self.plane_shown = True
        """False while a DEM is the ground (viewer.site): the plane, its grid and contours
        give way to it."""

    def draw(self, v: ControlValues) -> None:
        """Draw what changed of the site: ground, target and fire ring, wind arrow."""
        r = site_gradient(v)
        target_xy = np.array([v.target_east_m, v.target_north_m])
        # Big enough for the start point and the recovery beyond the target.
        half = max(60.0, v.start_distance_m + 35.0)
        center = np.round(target_xy / 10.0) * 10.0
        parts: dict[str, tuple[object, ...]] = {
            "ground": (
                v.grade_percent,
                v.uphill_deg,
                tuple(center),
                half,
                tuple(target_xy),
                self.plane_shown,
            ),
            "target": (
                v.grade_percent,
                v.uphill_deg,
                tuple(target_xy),
                v.fire_radius_m,
                v.fire_radius_auto,
            ),
            "wind": (
                v.wind_speed_mps,
                v.wind_from_deg,
                v.grade_percent,
                v.uphill_deg,
                tuple(target_xy),
            ),
        }
        with self._server.atomic():
            changed = {k for k, key in parts.items() if self._drawn.get(k) != key}
            if "ground" in changed:
                self._draw_ground(v, r, center, half, target_xy)
            if "target" in changed:
                self._draw_target(v, r, target_xy)
            if "wind" in changed:
                self._draw_wind(v, r, target_xy)
            self._drawn.update(parts)

    def _draw_ground(
        self,
        v: ControlValues,
        r: FloatArray,
        center: FloatArray,
        half: float,
        target_xy: FloatArray,
    ) -> None:
        """The terrain patch, its grid, the compass letters and the uphill arrow."""
        scene_api = self._server.scene
        if not self.plane_shown:
            for part in ("terrain", "grid", "grid_labels", "contours", "uphill", "uphill_label"):
                scene_api.remove_by_name(f"/site/{part}")
                self._board.drop(f"/site/{part}")
            return
        mesh = terrain.terrain_mesh(r, center, half)
        scene_api.add_mesh_simple(
            "/site/terrain",
            mesh.vertices,
            mesh.faces,
            color=terrain.TERRAIN_COLOR,
            side="double",
            receive_shadow=False,
            cast_shadow=False,
        )
        scene_api.add_line_segments(
            "/site/grid",
            terrain.grid_lines(r, center, half),
            terrain.GRID_COLOR,
            thickness=1.0,
            thickness_units="screen",
        )
        self._draw_grid_labels(r, center, half)
        self._draw_contours(v, r, center, half)
        # Outside the patch, where no wind arrow or plan label reaches.
        for letter, position in terrain.compass_labels(r, center, half + COMPASS_OUTSIDE_M):
            self._board.add(
                f"/site/compass/{letter}",
                letter,
                position,
                "compass",
                anchor="center-center",
                font_screen_scale=1.6,
            )
        self._draw_uphill(v, r, target_xy)

    def _draw_grid_labels(self, r: FloatArray, center: FloatArray, half: float) -> None:
        """Eastings along the south edge, northings along the west edge, every 20 m."""
        scene_api = self._server.scene
        scene_api.remove_by_name("/site/grid_labels")
        self._board.drop("/site/grid_labels")
        for k, (text, position) in enumerate(terrain.grid_labels(center, half, r)):
            self._board.add(f"/site/grid_labels/{k}", text, position, "grid", font_screen_scale=0.8)

    def _draw_contours(
        self, v: ControlValues, r: FloatArray, center: FloatArray, half: float
    ) -> None:
        """Lines of equal height, so the slope reads at a glance; none on level ground."""
        scene_api = self._server.scene
        scene_api.remove_by_name("/site/contours")
        self._board.drop("/site/contours")
        interval = terrain.contour_interval(v.grade_percent)
        if interval is None:
            return
        lines = terrain.contour_lines(r, center, half, interval)
        if not lines:
            return
        segments = np.array([ends for _, ends in lines])
        scene_api.add_line_segments(
            "/site/contours/lines", segments, CONTOUR_COLOR, thickness=1.5, thickness_units="screen"
        )
        labelled = lines[:: max(1, len(lines) // 4)]
        for k, (z, ends) in enumerate(labelled):
            self._board.add(
                f"/site/contours/label{k}",
                f"{z:+g} m",
                ends[0] * 0.75 + ends[1] * 0.25,
                "contour",
                anchor="center-center",
                font_screen_scale=0.8,
            )

    def _draw_uphill(self, v: ControlValues, r: FloatArray, target_xy: FloatArray) -> None:
        """The arrow up the slope, beside the target; none on level ground."""
        scene_api = self._server.scene
        uphill = terrain.uphill_arrow(r, target_xy + [6.0, 6.0], 10.0)
        if uphill is None:
            scene_api.remove_by_name("/site/uphill")
            scene_api.remove_by_name("/site/uphill_label")
            self._board.drop("/site/uphill_label")
            return
        scene_api.add_arrows(
            "/site/uphill",
            uphill[None],
            terrain.GRID_COLOR,
            shaft_radius=0.12,
            head_radius=0.45,
            head_length=1.2,
        )
        self._board.add(
            "/site/uphill_label",
            f"uphill {v.grade_percent:.0f} %",
            uphill[1] + [0.0, 0.0, 0.6],
            "uphill",
        )

    def _draw_target(self, v: ControlValues, r: FloatArray, target_xy: FloatArray) -> None:
        """The target post and the fire ring; every plan frame moves with the target."""
        scene_api = self._server.scene
        target = terrain.on_terrain(r, target_xy)
        # A pole taller than the vehicle is drawn wide (viewer.views.vehicle): the target
        # stays in sight when the vehicle passes in front of it.
        scene_api.add_cylinder(
            "/site/target",
            radius=0.2,
            height=TARGET_POLE_M,
            color=TARGET_COLOR,
            position=target + [0.0, 0.0, TARGET_POLE_M / 2.0],
            wxyz=(math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0),
        )
        self._board.add(
            "/site/target_label", "target", target + [0.0, 0.0, TARGET_POLE_M + 0.4], "target"
        )
        if v.fire_radius_auto:
            # The service's default radius comes with the plan: the plume of
            # viewer.views.safety draws the zone the plan was measured against.
            scene_api.remove_by_name("/site/fire_ring")
        else:
            scene_api.add_line_segments(
                "/site/fire_ring",
                terrain.ring(r, target_xy, v.fire_radius_m),
                terrain.FIRE_RING_COLOR,
                thickness=3.0,
                thickness_units="screen",
            )
        self._on_target_moved(target)

    def _draw_wind(self, v: ControlValues, r: FloatArray, target_xy: FloatArray) -> None:
        """The wind arrow upwind of the target, or none in calm air."""
        scene_api = self._server.scene
        arrow = wind.wind_arrow(v.wind_speed_mps, v.wind_from_deg, r, target_xy)
        if arrow is None:
            scene_api.remove_by_name("/site/wind")
            scene_api.remove_by_name("/site/wind_label")
            self._board.drop("/site/wind_label")
            return
        scene_api.add_arrows(
            "/site/wind",
            arrow[None],
            wind.WIND_COLOR,
            shaft_radius=0.15,
            head_radius=0.55,
            head_length=1.5,
        )
        self._board.add(
            "/site/wind_label",
            f"wind {v.wind_speed_mps:.1f} m/s from {v.wind_from_deg:.0f}°",
            # Above the arrow's head, near the target: its tail can reach the edge of
            # the terrain, where the compass letters are.
            arrow[1] + [0.0, 0.0, 1.5],
            "wind",
        )
