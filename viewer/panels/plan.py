"""The Plan folder: the Plan button, re-plan on change, framing, progress and status."""

from __future__ import annotations

import viser

from viewer.text.status import Tone, alert


class PlanPanel:
    """The operator's planning buttons and the status line that answers them.

    The app wires the buttons (``plan_button``, ``frame_button``); this keeps
    what they look like while a plan is under way.
    """

    def __init__(self, gui: viser.GuiApi) -> None:
        with gui.add_folder("Plan"):
            self.plan_button = gui.add_button(
                "Plan", icon=viser.Icon.ROCKET, hint="Plan the drop (P)"
            )
            self.auto_replan = gui.add_checkbox(
                "Re-plan on change",
                True,
                hint="After a plan, moving a control re-plans in the background",
            )
            self.frame_button = gui.add_button(
                "Frame plan",
                icon=viser.Icon.FOCUS_CENTERED,
                disabled=True,
                hint="The inspected plan from the side (F)",
            )
            self.frame_release_button = gui.add_button(
                "Frame release zone",
                icon=viser.Icon.ZOOM_IN,
                disabled=True,
                hint="Close on the release, the payload's fall and the clearance",
            )
            self.progress = gui.add_progress_bar(100.0, animated=True, visible=False)
            self.status = gui.add_html(alert("Set the scene, then press Plan.", "info"))

    def set_status(self, text: str, tone: Tone) -> None:
        self.status.content = alert(text, tone)

    def set_busy(self, busy: bool) -> None:
        """While the service plans: the progress bar shows and Plan cannot be pressed."""
        self.progress.visible = busy
        self.plan_button.disabled = busy
