"""The right-hand panel: the inspected plan as a summary, as plots, and compared; and the
sortie's tab.

The words and numbers come from :mod:`viewer.text.summary` (the verdict first), the
series from :mod:`viewer.plots.charts`; this lays them out in three tabs. A plan that
is not for the current inputs is shown greyed under a "not the current inputs" note.
"""

from __future__ import annotations

import html

import viser

import schemas
from viewer.geometry import manoeuvre, safety, terrain, wind
from viewer.panels.compare import ComparePanel
from viewer.plots.charts import CURSOR_SYNC_KEY, chart_axes, chart_title, plan_charts
from viewer.plots.stack import ChartStack
from viewer.text import summary
from viewer.text.glossary import explained

PLOTS_NOTE = (
    "Dashed: v_nd and v_max (eqs. 3-5), h_min, theta_ref, usable thrust. Green band and "
    "line: the release; grey band: the recovery; pink line: now in the animation. "
    "Drag to zoom, double-click to reset. Hover a symbol for what it is."
)
LEGEND = (
    (manoeuvre.STAGE_COLORS["approach"], "approach"),
    (manoeuvre.STAGE_COLORS["release"], "release"),
    (manoeuvre.STAGE_COLORS["recovery"], "recovery"),
    (manoeuvre.PAYLOAD_COLOR, "payload arc, impact, footprint"),
    (manoeuvre.CLEARANCE_COLOR, "minimum clearance"),
    (manoeuvre.FAILURE_WARNING_COLOR, "payload stuck: crash"),
    (manoeuvre.FAILURE_SAFE_COLOR, "payload stuck: recovers"),
    (manoeuvre.ABORT_GATE_COLOR, "abort gate: the last point to call the drop off"),
    (manoeuvre.STALE_COLOR, "plan not for the current inputs"),
    (safety.FAILSAFE_SURVIVES_COLOR, "failsafe branch (beaded): survives"),
    (safety.FAILSAFE_CRASH_COLOR, "failsafe branch (beaded): crashes"),
    (safety.CONVENTIONAL_COLOR, "conventional drop (ghost)"),
    (wind.WIND_COLOR, "wind"),
    (terrain.FIRE_RING_COLOR, "fire zone and plume"),
)
"""What the colours of the 3D view mean."""


def legend_html() -> str:
    """The legend as HTML swatches."""

    def swatch(color: tuple[int, int, int], text: str) -> str:
        r, g, b = color
        return (
            f'<span style="display:inline-block;width:0.9em;height:0.9em;'
            f'background:rgb({r},{g},{b});margin:0 0.3em 0 0.6em;vertical-align:-0.1em"></span>'
            f"{html.escape(text)}"
        )

    return (
        '<div style="font-size:0.8em;line-height:1.7">'
        + "".join(swatch(c, t) for c, t in LEGEND)
        + "</div>"
    )


def plans_legend_html(plans: list[tuple[tuple[int, int, int], str, str | None, bool]]) -> str:
    """The kept plans as swatches: the inspected one is drawn in the stage colours."""
    rows = []
    for (r, g, b), label, tag, inspected in plans:
        prefix = f"<b>{tag}</b> " if tag else ""
        note = " (inspected: stage colours)" if inspected else ""
        rows.append(
            f'<div class="firedrop-plan-legend"><span style="display:inline-block;width:1.4em;'
            f'height:0.3em;background:rgb({r},{g},{b});margin:0 0.4em 0.15em 0.6em"></span>'
            f"{prefix}{html.escape(label)}{note}</div>"
        )
    return '<div style="font-size:0.8em;line-height:1.6">' + "".join(rows) + "</div>"


class ResultPanel:
    """The Summary, Plots, Compare and Sortie tabs, docked on the right."""

    def __init__(self, server: viser.ViserServer, compare: ComparePanel) -> None:
        self._server = server
        gui = self._gui = server.gui
        gui.main_panel.dock_left()
        panel = gui.add_panel()
        with panel.add_tab("Summary", viser.Icon.LIST_DETAILS):
            self.summary = gui.add_html("<p>No plan yet: press <b>Plan</b>.</p>")
            self.flight_box = gui.add_html("")  # written by viewer.views.flown.FlownView
            self.risk_box = gui.add_html("")  # written by viewer.views.risk.RiskView
            gui.add_html(legend_html())
            self.plans_legend = gui.add_html("")
        with panel.add_tab("Plots", viser.Icon.CHART_LINE):
            self.plots_note = gui.add_html("<p>The plots appear with the first plan.</p>")
            self.plots_folder = gui.add_folder(None)
            # Filled by viewer.site.panel.SitePanel over a DEM: the terrain profile.
            self.profile_folder = gui.add_folder(None)
        self.charts = ChartStack(server, self.plots_folder, CURSOR_SYNC_KEY, now_line=True)
        with panel.add_tab("Compare", viser.Icon.ARROWS_LEFT_RIGHT):
            compare.add_table()
        # Filled by viewer.sortie.panel.SortiePanel: the sortie in words and its timeline.
        self.sortie_tab = panel.add_tab("Sortie", viser.Icon.ROUTE)
        panel.dock_right()
        panel.set_width(380)
        self.panel = panel

    def show(self, plan: schemas.Plan, stale: str | None = None) -> None:
        """Summarise and plot ``plan``; ``stale`` says why it is not for the current inputs."""
        self.mark(plan, stale)
        self.show_charts(plan)

    def mark(self, plan: schemas.Plan, stale: str | None) -> None:
        """The summary of ``plan`` again, stale with why, or current (the charts stay)."""
        self.summary.content = summary.summary_html(plan, stale)

    def show_plans(self, plans: list[tuple[tuple[int, int, int], str, str | None, bool]]) -> None:
        """The kept plans' colours: (colour, label, A/B tag, inspected) each."""
        self.plans_legend.content = plans_legend_html(plans)

    def show_time(self, t_s: float) -> None:
        """Move the plots' now line to the animation's time ``t_s``."""
        self.charts.move_now(t_s)

    def show_charts(self, plan: schemas.Plan) -> None:
        """Plot ``plan`` (after the summary: the decision reads before the charts draw)."""
        self.plots_note.content = (
            f'<div style="font-size:0.8em;font-style:italic">{explained(PLOTS_NOTE)}</div>'
        )
        charts = plan_charts(plan)
        start_s = float(charts[0].data[0][0])
        self.charts.show(
            charts,
            [chart_title(c, plan) for c in charts],
            [chart_axes(c) for c in charts],
            now_s=start_s,
        )
