"""Comparing two kept plans: the Compare A and B choices, the table that compares them, and
their charts overlaid."""

from __future__ import annotations

import viser

from viewer.panels.handles import set_value
from viewer.plots import overlay
from viewer.plots.stack import ChartStack
from viewer.session.history import KeptPlan, PlanHistory
from viewer.text import summary

NOT_TWO = "Choose two different plans under **Plans** to compare."
OVERLAY_SYNC_KEY = "firedrop-compare"
"""The overlay's charts share a cursor of their own: their time is since each plan's start."""
OVERLAY_NOTE = (
    "A (blue) and B (red) overlaid, on the time since each plan's start; "
    "a second curve of one plan (v_z) is dotted."
)


class ComparePanel:
    """Two plans side by side (:func:`viewer.text.summary.comparison_markdown`) and overlaid
    (:func:`viewer.plots.overlay.overlay_charts`).

    The choices go where the panel is built (the Plans folder); the table and the
    overlay go where :meth:`add_table` is called (the Compare tab).
    """

    def __init__(self, server: viser.ViserServer, history: PlanHistory) -> None:
        self._server = server
        gui = self._gui = server.gui
        self._history = history
        self.a = gui.add_dropdown("Compare A", ("-",), initial_value="-")
        self.b = gui.add_dropdown("Compare B", ("-",), initial_value="-")
        self.a.on_update(lambda _: self.refresh())
        self.b.on_update(lambda _: self.refresh())
        self.table: viser.GuiHtmlHandle | None = None
        self.overlay: ChartStack | None = None
        self._overlaid: tuple[str, str] | None = None

    def add_table(self) -> None:
        """The table, then the overlay's note and charts, where this is called."""
        self.table = self._gui.add_html("Keep two plans to compare them.")
        self.overlay_note = self._gui.add_markdown("", visible=False)
        self.overlay = ChartStack(self._server, self._gui.add_folder(None), OVERLAY_SYNC_KEY)

    def offer(self, labels: list[str], a: str, b: str) -> None:
        """Offer the kept plans' ``labels`` and choose ``a`` and ``b``."""
        self.a.options = labels
        self.b.options = labels
        set_value(self.a, a)
        set_value(self.b, b)

    def refresh(self) -> None:
        """Compare the chosen plans, or ask for two different ones."""
        if self.table is None:
            return
        a = self._history.by_label(self.a.value)
        b = self._history.by_label(self.b.value)
        if a is None or b is None or a is b:
            self.table.content = NOT_TWO
            self._overlay(None)
            return
        self.table.content = summary.comparison_html(a.plan, b.plan, a.label, b.label)
        self._overlay((a, b))

    def _overlay(self, pair: tuple[KeptPlan, KeptPlan] | None) -> None:
        """Overlay the pair's charts, or clear them; a pair already drawn is left alone
        (choosing A and then B refreshes twice)."""
        if self.overlay is None:
            return
        keys = None if pair is None else (pair[0].key, pair[1].key)
        if keys == self._overlaid:
            return
        self._overlaid = keys
        self.overlay_note.visible = pair is not None
        if pair is None:
            self.overlay.clear()
            return
        charts = overlay.overlay_charts(pair[0].plan, pair[1].plan)
        self.overlay_note.content = OVERLAY_NOTE
        self.overlay.show(
            charts, [c.title for c in charts], [overlay.overlay_axes(c) for c in charts]
        )

    def chosen(self) -> tuple[KeptPlan, KeptPlan] | None:
        """The two different plans chosen as A and B, if there are two."""
        a = self._history.by_label(self.a.value)
        b = self._history.by_label(self.b.value)
        return None if a is None or b is None or a is b else (a, b)
