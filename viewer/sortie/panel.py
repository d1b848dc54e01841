"""The Sortie folder (left) and the Sortie tab (right).

The folder: *Load sortie* (a ``SortieRequest`` file, planned at once), or a fire line
typed at the current site (its wind, slope, vehicle and payload) with its base, side,
spacing and number of vehicles, and *Plan sortie*; while the service plans it, a
progress bar and ``planning drops: k of n done``; then *Drop* and *Open drop in plan
view*, *Show sortie* and *Frame sortie*. The tab: the sortie in words
(:mod:`viewer.text.sortie`) over its timeline chart (:mod:`viewer.plots.timeline`).
"""

from __future__ import annotations

import html
from collections.abc import Callable
from typing import Any, Literal

import pydantic
import viser

import schemas
from viewer.panels.controls import ControlPanel
from viewer.panels.handles import set_value
from viewer.plots.timeline import timeline_axes, timeline_chart, timeline_scales
from viewer.session.sorties import SortieRun, SortieService
from viewer.sortie.request import (
    COORDINATE_MODES,
    SortieInputs,
    read_sortie,
    sortie_request,
)
from viewer.text import sortie as words
from viewer.text.status import Tone

NO_DROP = "(no sortie yet)"
HOLD_SIDES: tuple[Literal["right", "left"], ...] = ("right", "left")
DEFAULT_LINE = "-100, 40; 0, 45; 100, 40"
DEFAULT_BASE = "0, -120"
SORTIE_DEADLINE_S = 10.0
"""Each drop's plan's deadline (the service's default cap, FIREDROP_MAX_DEADLINE_S)."""

Shown = Callable[[schemas.Sortie, dict[str, schemas.Plan]], None]


class SortiePanel:
    """The Sortie folder and tab; ``on_shown`` draws a planned sortie, ``on_open`` opens
    one of its drops (its plan id), ``report`` speaks in the status line."""

    def __init__(
        self,
        server: viser.ViserServer,
        tab: viser.GuiTabHandle,
        service: SortieService,
        controls: ControlPanel,
        on_shown: Shown,
        on_open: Callable[[schemas.SortieDrop], None],
        report: Callable[[str, Tone], None],
    ) -> None:
        gui = self._gui = server.gui
        self._server = server
        self._controls = controls
        self._on_shown = on_shown
        self._on_open = on_open
        self._report = report
        self.sortie: schemas.Sortie | None = None
        self.run = SortieRun(service, self._progress, self._done, self._failed)
        self.folder = gui.add_folder("Sortie", expand_by_default=False)
        with self.folder:
            self._build_inputs(gui)
            self.plan_button = gui.add_button("Plan sortie", icon=viser.Icon.ROUTE)
            self.progress = gui.add_progress_bar(0.0, visible=False, animated=True)
            self.status = gui.add_html("")
            self.drop = gui.add_dropdown("Drop", (NO_DROP,), disabled=True)
            self.open_button = gui.add_button(
                "Open drop in plan view",
                disabled=True,
                hint="Fetch the drop's plan (GET /v1/plans/{plan_id}) and inspect it",
            )
            self.show_box = gui.add_checkbox("Show sortie", True)
            self.frame_button = gui.add_button("Frame sortie", disabled=True)
        with tab:
            self.words = gui.add_html("<p>No sortie yet: see the Sortie folder.</p>")
            self.chart_folder = gui.add_folder(None)
        self._chart: viser.GuiUplotHandle | None = None
        self.load_button.on_upload(self._load)
        self.plan_button.on_click(lambda _: self.submit_typed())
        self.open_button.on_click(lambda _: self.open_chosen())

    def _build_inputs(self, gui: viser.GuiApi) -> None:
        self.load_button = gui.add_upload_button(
            "Load sortie",
            icon=viser.Icon.UPLOAD,
            mime_type="application/json",
            hint="A SortieRequest JSON (examples/sortie.json); it is planned at once",
        )
        self.line = gui.add_text(
            "Fire line",
            DEFAULT_LINE,
            hint="Positions 'a, b; a, b; ...' in the coordinates below, along the line",
        )
        self.base = gui.add_text("Base", DEFAULT_BASE, hint="Where the vehicles refill")
        self.mode = gui.add_dropdown("Coordinates", COORDINATE_MODES)
        self.hold_side = gui.add_dropdown(
            "Hold side",
            HOLD_SIDES,
            hint="The side of the line, looking along it, the fire advances toward",
        )
        self.spacing = gui.add_number("Spacing (m)", 100.0, min=1.0, max=100000.0, step=1.0)
        self.vehicles = gui.add_number("Vehicles", 2, min=1, max=6, step=1)

    def inputs(self) -> SortieInputs:
        return SortieInputs(
            line=self.line.value,
            base=self.base.value,
            mode=self.mode.value,
            hold_side=self.hold_side.value,
            spacing_m=float(self.spacing.value),
            vehicles=int(self.vehicles.value),
        )

    # Sending.

    def submit_typed(self) -> None:
        """The typed line at the current site, sent."""
        try:
            request = sortie_request(
                self.inputs(), self._controls.values(), self._controls.request()
            )
        except pydantic.ValidationError as exc:
            self._say(f"Not a sortie: {_first_error(exc)}", "error")
            return
        except ValueError as exc:
            self._say(f"Not a sortie: {exc}", "error")
            return
        self.submit(request)

    def _load(self, event: viser.GuiEvent) -> None:
        upload = self.load_button.value
        try:
            request = read_sortie(upload.content)
        except pydantic.ValidationError as exc:
            self._say(f"{upload.name} is not a sortie: {_first_error(exc)}", "error")
            return
        except ValueError as exc:
            self._say(f"{upload.name} is not a sortie: {exc}", "error")
            return
        self.submit(request)

    def submit(self, request: schemas.SortieRequest) -> bool:
        """Send ``request`` to the service; False while another sortie is under way."""
        if not self.run.start(request, SORTIE_DEADLINE_S):
            self._say("A sortie is being planned; wait for it.", "warning")
            return False
        self.plan_button.disabled = True
        self._set_progress(0.0)
        self.progress.visible = True
        self._say(f"Sending the sortie {request.name or ''}".strip() + "...", "info")
        return True

    def _set_progress(self, percent: float) -> None:
        # viser's progress bar takes its value like an input, which its types do not say.
        bar: Any = self.progress
        bar.value = percent

    # The worker's callbacks.

    def _progress(self, job: schemas.SortieJob) -> None:
        self._set_progress(100.0 * job.drops_done / max(job.drops_total, 1))
        self._say(words.progress_text(job), "info", status_line=False)

    def _failed(self, message: str) -> None:
        self.plan_button.disabled = False
        self.progress.visible = False
        self._say(f"Sortie not planned: {message}", "error")

    def _done(self, sortie: schemas.Sortie, plans: dict[str, schemas.Plan]) -> None:
        self.plan_button.disabled = False
        self.progress.visible = False
        self.show(sortie, plans)

    # Showing.

    def show(self, sortie: schemas.Sortie, plans: dict[str, schemas.Plan]) -> None:
        """The sortie in words and as its timeline; the drops offered; then drawn."""
        self.sortie = sortie
        with self._server.atomic():
            self.words.content = words.sortie_html(sortie)
            self._show_chart(sortie)
            labels = [words.drop_label(d) for d in sortie.drops] or [NO_DROP]
            self.drop.options = labels
            chosen = next((d for d in sortie.drops if d.status == "optimal"), None)
            set_value(self.drop, labels[0] if chosen is None else words.drop_label(chosen))
            self.drop.disabled = not sortie.drops
            self.open_button.disabled = chosen is None
            self.frame_button.disabled = False
        self._say(words.headline(sortie) + "; " + words.rate_words(sortie), "info")
        self._on_shown(sortie, plans)

    def _show_chart(self, sortie: schemas.Sortie) -> None:
        chart = timeline_chart(sortie)
        if self._chart is not None:
            self._chart.remove()
        with self.chart_folder:
            self._chart = self._gui.add_uplot(
                data=chart.data,
                series=chart.series,
                title=chart.title,
                legend={"live": False},
                scales=timeline_scales(sortie),
                axes=timeline_axes(sortie),
                aspect=1.4,
            )

    def chosen(self) -> schemas.SortieDrop | None:
        if self.sortie is None:
            return None
        return next((d for d in self.sortie.drops if words.drop_label(d) == self.drop.value), None)

    def open_chosen(self) -> None:
        drop = self.chosen()
        if drop is None or drop.plan_id is None or drop.status != "optimal":
            why = "no plan" if drop is None else (drop.reason or drop.status)
            self._say(f"That drop has no plan to open: {why}", "warning")
            return
        self._on_open(drop)

    def _say(self, text: str, tone: Tone, status_line: bool = True) -> None:
        """``text`` under the Plan sortie button, and (``status_line``) in the status line."""
        self.status.content = (
            f'<div class="firedrop-sortie-status" style="font-size:0.85em">'
            f"{html.escape(text)}</div>"
        )
        if status_line:
            self._report(text, tone)

    def close(self) -> None:
        self.run.close()


def _first_error(exc: pydantic.ValidationError) -> str:
    """The schema's first complaint, at its field: what the service would say."""
    error = exc.errors()[0]
    where = ".".join(str(p) for p in error["loc"])
    more = f" (and {exc.error_count() - 1} more)" if exc.error_count() > 1 else ""
    return f"{where}: {error['msg']}{more}"
