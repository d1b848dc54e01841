"""The inspected plan's latest flight: ``/flown`` in the scene and the summary's flight box.

The flown path (:mod:`viewer.geometry.flown`) is drawn over the planned one in its own
colour with the label "flown", the payload's predicted landing as a sphere on it; the
summary's flight box (:mod:`viewer.text.flown`) gives the outcome, the landing and the miss.
A plan without flights shows neither; a service that could not say shows why in the box.
"""

from __future__ import annotations

import viser

import schemas
from viewer.geometry.flown import FLOWN_COLOR, FLOWN_LABEL, flown_geometry
from viewer.geometry.terrain import FloatArray
from viewer.geometry.trajectory import Trajectory
from viewer.text.flown import flight_html
from viewer.views.labels import LabelBoard

ROOT = "/flown"
LANDING_RADIUS_M = 0.35


class FlownView:
    """Draws a plan's latest flight at the target, and writes the summary's flight box."""

    def __init__(
        self, server: viser.ViserServer, box: viser.GuiHtmlHandle, board: LabelBoard
    ) -> None:
        self._server = server
        self._scene = server.scene
        self._board = board
        self.box = box
        self.flight: schemas.Flight | None = None

    def show(
        self,
        plan: schemas.Plan,
        flight: schemas.Flight | None,
        target: FloatArray,
        count: int = 1,
        note: str | None = None,
    ) -> None:
        """Draw ``flight`` of ``plan`` at ``target`` (None: clear, and say ``note``)."""
        self.clear()
        self.box.content = flight_html(flight, count, note)
        if flight is not None:
            self._draw(plan, flight, target)
        self.flight = flight

    def _draw(self, plan: schemas.Plan, flight: schemas.Flight, target: FloatArray) -> None:
        planned = Trajectory.from_plan(plan).position_m if len(plan.trajectory) > 1 else None
        geometry = flown_geometry(flight.report, planned)
        if geometry is None:
            return
        with self._server.atomic():
            self._scene.add_frame(ROOT, show_axes=False, position=target)
            self._board.move_frame(ROOT, target)
            self._scene.add_line_segments(
                f"{ROOT}/path",
                geometry.segments,
                FLOWN_COLOR,
                thickness=3.0,
                thickness_units="screen",
            )
            self._board.add(f"{ROOT}/label", FLOWN_LABEL, geometry.label_at_m, "flown", frame=ROOT)
            if geometry.landing_m is not None:
                self._scene.add_icosphere(
                    f"{ROOT}/landing",
                    radius=LANDING_RADIUS_M,
                    color=FLOWN_COLOR,
                    position=geometry.landing_m,
                    subdivisions=2,
                )

    def clear(self) -> None:
        self.flight = None
        self.box.content = ""
        self._scene.remove_by_name(ROOT)
        self._board.drop(ROOT)

    def move_to(self, target: FloatArray) -> None:
        """A plan is relative to its target: its flight follows it."""
        handle = self._scene.get_handle_by_name(ROOT)
        if handle is not None:
            handle.position = target
            self._board.move_frame(ROOT, target)
