"""The Plan folder: the Plan button, re-plan on change, framing, progress and status.

The status line says what happened, once; a refusal also comes as a notification on
every browser (viser shows it over the scene, where the operator looks), and the
solvers' line says how far the service's background compile is.
"""

from __future__ import annotations

from typing import Literal

import viser

from viewer.text.status import Tone, alert

NOTIFICATION_COLORS: dict[Tone, Literal["red", "yellow", "blue"]] = {
    "error": "red",
    "warning": "yellow",
    "info": "blue",
}
NOTIFICATION_TITLES: dict[Tone, str] = {
    "error": "Refused",
    "warning": "No drop planned",
    "info": "firedrop",
}


class PlanPanel:
    """The operator's planning buttons and the status line that answers them.

    The app wires the buttons (``plan_button``, ``frame_button``); this keeps
    what they look like while a plan is under way.
    """

    def __init__(self, gui: viser.GuiApi, server: viser.ViserServer | None = None) -> None:
        self._server = server
        self._notices: list[viser.NotificationHandle] = []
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
            self.solvers = gui.add_html("")

    def set_status(self, text: str, tone: Tone) -> None:
        self.status.content = alert(text, tone)

    def set_solvers(self, text: str) -> None:
        """The service's solvers, e.g. ``solvers: 7 of 19 compiled`` (empty: nothing to say)."""
        self.solvers.content = (
            f'<div class="firedrop-solvers" style="font-size:0.75em;opacity:0.8">{text}</div>'
            if text
            else ""
        )

    def notify(self, text: str, tone: Tone) -> None:
        """A notification on every browser, replacing the last one (one refusal, once)."""
        if self._server is None:
            return
        for old in self._notices:
            old.remove()
        self._notices = [
            client.add_notification(
                NOTIFICATION_TITLES[tone],
                text,
                with_close_button=True,
                color=NOTIFICATION_COLORS[tone],
            )
            for client in self._server.get_clients().values()
        ]

    def clear_notice(self) -> None:
        """Take the last notification down (the inputs planned, or are the plan's again)."""
        for old in self._notices:
            old.remove()
        self._notices = []

    def set_busy(self, busy: bool) -> None:
        """While the service plans: the progress bar shows and Plan cannot be pressed."""
        self.progress.visible = busy
        self.plan_button.disabled = busy
