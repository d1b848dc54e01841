"""The plan's risk on screen: the Risk folder, the risk box of the summary, and ``/risk``.

The inspected plan's landing ellipses (50 % and 90 %), its clearance band
and, when the operator ticks *Show sampled flights*, a few sampled
closed-loop flights with their landings, all in a frame at the target
(:mod:`viewer.geometry.risk`); the figures in the summary's risk box
(:mod:`viewer.text.risk`), which warns when a ground-contact probability
passes the threshold set in the folder.
"""

from __future__ import annotations

import viser

import schemas
from viewer.geometry import manoeuvre, risk
from viewer.geometry.risk import SAMPLE_FLIGHTS
from viewer.geometry.terrain import FloatArray
from viewer.text.risk import CONTACT_THRESHOLD, risk_html

ROOT = "/risk"
ELLIPSE_COLORS = {"50 %": (20, 20, 160), "90 %": (110, 110, 230)}
BAND_COLOR = (90, 140, 220)
BAND_WARNING_COLOR = (220, 40, 30)
SAMPLE_COLOR = (70, 70, 70)


class RiskView:
    """The Risk folder (threshold, sampled flights), the summary's risk box, ``/risk``."""

    def __init__(self, server: viser.ViserServer, box: viser.GuiHtmlHandle) -> None:
        self._server = server
        self._scene = server.scene
        self.box = box
        self.plan: schemas.Plan | None = None
        gui = server.gui
        with gui.add_folder("Risk", expand_by_default=False):
            self.threshold = gui.add_number(
                "Warn above P(contact)",
                initial_value=CONTACT_THRESHOLD,
                min=0.0,
                max=1.0,
                step=1e-4,
                hint="The risk box turns red when a loop's ground-contact probability "
                "passes this share",
            )
            self.show_samples = gui.add_checkbox(
                "Show sampled flights",
                initial_value=False,
                hint=f"Draw {SAMPLE_FLIGHTS} of the Monte Carlo's closed-loop flights",
            )
        self.threshold.on_update(lambda _: self._write_box())
        self.show_samples.on_update(lambda _: self._set_samples_visible())

    def show(self, plan: schemas.Plan, target: FloatArray) -> None:
        """Draw the risk of ``plan`` (the inspected one) at ``target``."""
        self.plan = plan
        self._write_box()
        with self._server.atomic():
            self._scene.remove_by_name(ROOT)
            self._scene.add_frame(ROOT, show_axes=False, position=target)
            for ellipse in risk.landing_ellipses(plan):
                self._scene.add_line_segments(
                    f"{ROOT}/landing_{ellipse.label[:2]}",
                    manoeuvre.polyline_segments(ellipse.points_m),
                    ELLIPSE_COLORS[ellipse.label],
                    thickness=3.0,
                    thickness_units="screen",
                )
            self._draw_band(plan)
            self._draw_samples(plan)

    def move_to(self, target: FloatArray) -> None:
        handle = self._scene.get_handle_by_name(ROOT)
        if handle is not None:
            handle.position = target

    def _write_box(self) -> None:
        if self.plan is not None:
            self.box.content = risk_html(self.plan, float(self.threshold.value))

    def _draw_band(self, plan: schemas.Plan) -> None:
        band = risk.clearance_band(plan)
        if band is None:
            return
        warn = risk.band_reaches_terrain(plan)
        self._scene.add_mesh_simple(
            f"{ROOT}/clearance_band",
            band[0],
            band[1],
            color=BAND_WARNING_COLOR if warn else BAND_COLOR,
            opacity=0.3,
            side="double",
            cast_shadow=False,
            receive_shadow=False,
        )

    def _draw_samples(self, plan: schemas.Plan) -> None:
        paths = risk.sample_flight_paths(plan)
        if not paths:
            return
        self._scene.add_frame(
            f"{ROOT}/samples", show_axes=False, visible=bool(self.show_samples.value)
        )
        for i, path in enumerate(paths):
            self._scene.add_line_segments(
                f"{ROOT}/samples/flight{i}",
                manoeuvre.polyline_segments(path),
                SAMPLE_COLOR,
                thickness=1.0,
                thickness_units="screen",
            )
        self._scene.add_point_cloud(
            f"{ROOT}/samples/landings",
            points=risk.sample_landings(plan) + [0.0, 0.0, 0.1],
            colors=SAMPLE_COLOR,
            point_size=0.3,
            point_shape="circle",
        )

    def _set_samples_visible(self) -> None:
        handle = self._scene.get_handle_by_name(f"{ROOT}/samples")
        if handle is not None:
            handle.visible = bool(self.show_samples.value)
