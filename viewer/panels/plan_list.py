"""The Plans folder: one checkbox per kept plan, and the choice of the one to inspect."""

from __future__ import annotations

from collections.abc import Callable

import viser

from viewer.panels.handles import set_value
from viewer.session.history import KeptPlan, PlanHistory


class PlanList:
    """Lists the kept plans; the operator hides them or picks the one to inspect.

    ``folder`` is the Plans folder: other controls about the kept plans (the
    comparison) go in it too.
    """

    def __init__(
        self,
        gui: viser.GuiApi,
        history: PlanHistory,
        on_visible: Callable[[KeptPlan, bool], None],
        on_inspect: Callable[[KeptPlan], None],
    ) -> None:
        self._gui = gui
        self._history = history
        self._on_visible = on_visible
        self._on_inspect = on_inspect
        self._checkboxes: dict[str, viser.GuiCheckboxHandle] = {}
        self.folder = gui.add_folder("Plans")
        with self.folder:
            self.note = gui.add_markdown("No plans yet.")
            self.shown = gui.add_folder("Shown", expand_by_default=True)
            self.inspect = gui.add_dropdown("Inspect", ("-",), initial_value="-")
        self.inspect.on_update(self._on_choose)

    def add(self, kept: KeptPlan, evicted: list[KeptPlan]) -> None:
        """List a new plan (ticked, inspected) in place of the ``evicted`` ones."""
        for old in evicted:
            checkbox = self._checkboxes.pop(old.key, None)
            if checkbox is not None:
                checkbox.remove()
        with self.shown:
            checkbox = self._gui.add_checkbox(kept.label, True)
        checkbox.on_update(lambda _: self._on_visible(kept, checkbox.value))
        self._checkboxes[kept.key] = checkbox
        self.note.content = f"Last {self._history.capacity} plans are kept; untick to hide one."
        self.inspect.options = self._history.labels()
        set_value(self.inspect, kept.label)

    def tick(self, kept: KeptPlan, shown: bool) -> None:
        """Tick or untick a plan's checkbox, as the operator would."""
        checkbox = self._checkboxes.get(kept.key)
        if checkbox is not None:
            set_value(checkbox, shown)

    def _on_choose(self, event: viser.GuiEvent) -> None:
        if event.client is None:
            return  # The app chose it.
        kept = self._history.by_label(self.inspect.value)
        if kept is not None:
            self._on_inspect(kept)
