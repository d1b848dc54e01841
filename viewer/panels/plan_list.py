"""The Plans folder: the kept plans listed, and the choice of the one to inspect.

Only the plans chosen are drawn in the scene (the inspected one, and Compare's A and
B); the list names every kept plan by its label, which says how it differs from the
plan before it, and marks the ones on screen.
"""

from __future__ import annotations

import html
from collections.abc import Callable

import viser

from viewer.panels.handles import set_value
from viewer.session.history import KeptPlan, PlanHistory


def plans_list_html(history: PlanHistory, drawn: set[str], inspected: str | None) -> str:
    """Every kept plan, newest first, those drawn in the scene in bold with where."""
    rows = []
    for kept in reversed(list(history)):
        where = []
        if kept.key == inspected:
            where.append("inspected")
        if kept.key in drawn and kept.key != inspected:
            where.append("drawn")
        mark = f" <i>({', '.join(where)})</i>" if where else ""
        text = html.escape(kept.label)
        rows.append(
            f'<li class="firedrop-kept" data-key="{kept.key}">'
            + (f"<b>{text}</b>" if kept.key in drawn else text)
            + f"{mark}</li>"
        )
    return (
        '<div style="font-size:0.8em">In the scene: the inspected plan and Compare\'s A and B.'
        f'<ul style="margin:2px 0 0 1.1em;padding:0">{"".join(rows)}</ul></div>'
    )


class PlanList:
    """Lists the kept plans; the operator picks the one to inspect.

    ``folder`` is the Plans folder: other controls about the kept plans (the
    comparison) go in it too.
    """

    def __init__(
        self,
        gui: viser.GuiApi,
        history: PlanHistory,
        on_inspect: Callable[[KeptPlan], None],
    ) -> None:
        self._gui = gui
        self._history = history
        self._on_inspect = on_inspect
        self.folder = gui.add_folder("Plans")
        with self.folder:
            self.note = gui.add_html("No plans yet.")
            self.inspect = gui.add_dropdown("Inspect", ("-",), initial_value="-")
        self.inspect.on_update(self._on_choose)

    def add(self, kept: KeptPlan) -> None:
        """List a new plan, inspected."""
        self.inspect.options = self._history.labels()
        set_value(self.inspect, kept.label)

    def show(self, drawn: set[str], inspected: str | None) -> None:
        """Say which kept plans the scene draws (their keys) and which one is inspected."""
        self.note.content = plans_list_html(self._history, drawn, inspected)

    def _on_choose(self, event: viser.GuiEvent) -> None:
        if event.client is None:
            return  # The app chose it.
        kept = self._history.by_label(self.inspect.value)
        if kept is not None:
            self._on_inspect(kept)
