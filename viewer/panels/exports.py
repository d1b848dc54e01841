"""The Export folder: the inspected plan in every export format, its JSON, and its URL.

The export text comes from the service (``GET /v1/plans/{id}/trajectory?format=``,
docs/service.md, Exports and Flight stacks); the viewer only hands it to the
browser as a file. The plan's URL is the service's ``/v1/plans/{id}``, for a
ground station to fetch. While the plan shown is not for the current inputs, nothing
can be downloaded: a file of the old plan would fly what the operator no longer asks.
"""

from __future__ import annotations

import html
import typing
from collections.abc import Callable

import viser

import schemas
from firedrop.client import PlanningError, TrajectoryFormat
from viewer.text.status import Tone, alert

STALE_EXPORT_NOTE = (
    "Export is off: the plan shown is not for the current inputs. Plan them, or set the "
    "inputs back to the plan's."
)

EXPORT_FORMATS: tuple[TrajectoryFormat, ...] = typing.get_args(TrajectoryFormat)
"""Every format the service exports, in the client's order."""

FILE_SUFFIXES: dict[str, str] = {
    "json": "trajectory.json",
    "csv": "trajectory.csv",
    "mrs": "mrs.txt",
    "px4": "px4.csv",
    "qgc": "qgc.plan",
    "px4_setpoints": "setpoints-px4.csv",
    "ardupilot_guided": "setpoints-ardupilot.csv",
    "px4_params": "limits-px4.params",
    "ardupilot_params": "limits-ardupilot.parm",
    "mrs_meta": "mrs.json",
    "ardupilot_waypoints": "fallback-untimed.waypoints",
}
"""How each format's file ends, so a ground station's file dialog knows it."""


class ExportService(typing.Protocol):
    """What exporting asks of the service (:class:`firedrop.client.FiredropClient`)."""

    base_url: str

    def trajectory(self, plan_id: str, format: TrajectoryFormat = "json") -> str: ...


def export_filename(plan: schemas.Plan, format: str) -> str:
    """``firedrop-<plan id>-<suffix>``: one plan's files sort together."""
    return f"firedrop-{plan.id}-{FILE_SUFFIXES.get(format, format)}"


def plan_url(base_url: str, plan: schemas.Plan) -> str:
    """Where the service serves ``plan``."""
    return f"{base_url.rstrip('/')}/v1/plans/{plan.id}"


def plan_url_html(url: str) -> str:
    """The plan's URL as a link and a copy button (viser has no clipboard call of its own:
    the browser's ``navigator.clipboard`` does it, on the page's own origin)."""
    quoted = html.escape(url, quote=True)
    return (
        '<div class="firedrop-plan-url" style="font-size:0.8em;word-break:break-all">'
        f'<a href="{quoted}" target="_blank" rel="noopener">{quoted}</a> '
        f'<button type="button" class="firedrop-copy-url" data-url="{quoted}" '
        'onclick="navigator.clipboard.writeText(this.dataset.url)'
        ".then(() => { this.textContent = 'copied'; })\">copy plan URL</button></div>"
    )


class ExportPanel:
    """Download buttons for the inspected plan; ``report`` puts a refusal in the status line."""

    def __init__(
        self, gui: viser.GuiApi, service: ExportService, report: Callable[[str, Tone], None]
    ) -> None:
        self._service = service
        self._report = report
        self._plan: schemas.Plan | None = None
        with gui.add_folder("Export", expand_by_default=False):
            self.format = gui.add_dropdown("Export format", EXPORT_FORMATS, initial_value="csv")
            self.download = gui.add_button(
                "Download export", icon=viser.Icon.DOWNLOAD, disabled=True
            )
            self.download_plan = gui.add_button(
                "Download plan JSON", icon=viser.Icon.FILE_CODE, disabled=True
            )
            self.note = gui.add_html("")
            self.url = gui.add_html("")
        self.stale = False
        self._shown: schemas.Plan | None = None
        """The plan the buttons were last set for."""
        self.download.on_click(self._download_export)
        self.download_plan.on_click(self._download_plan)

    def show(self, plan: schemas.Plan, stale: bool = False) -> None:
        """Offer ``plan``'s files (an infeasible plan has its JSON, but nothing to fly);
        none while ``stale`` (the plan is not for the current inputs)."""
        self._plan = plan
        self.url.content = plan_url_html(plan_url(self._service.base_url, plan))
        self.set_stale(stale)

    def set_stale(self, stale: bool) -> None:
        """Turn the downloads off while the plan shown is not for the current inputs."""
        if stale == self.stale and self._shown is self._plan:
            return  # nothing to send
        self.stale, self._shown = stale, self._plan
        plan = self._plan
        self.download.disabled = stale or plan is None or not plan.trajectory
        self.download_plan.disabled = stale or plan is None
        self.note.content = (
            alert(STALE_EXPORT_NOTE, "warning") if stale and plan is not None else ""
        )

    def _download_export(self, event: viser.GuiEvent) -> None:
        plan, format = self._plan, typing.cast(TrajectoryFormat, self.format.value)
        if plan is None or plan.id is None or event.client is None or self.stale:
            return
        try:
            text = self._service.trajectory(plan.id, format=format)
        except PlanningError as exc:
            self._report(str(exc), "error")
            return
        event.client.send_file_download(
            export_filename(plan, format), text.encode(), save_immediately=True
        )

    def _download_plan(self, event: viser.GuiEvent) -> None:
        if self._plan is None or event.client is None or self.stale:
            return
        event.client.send_file_download(
            f"firedrop-{self._plan.id}-plan.json",
            self._plan.model_dump_json(indent=2).encode(),
            save_immediately=True,
        )
