"""Keyboard shortcuts: Space plays or pauses, F frames the plan, P plans.

Viser 1.1 has no raw key events for an app, but its command palette takes a
hotkey per command (``GuiApi.add_command(hotkey=...)``, marked experimental): the
browser binds the key with Mantine's ``useHotkeys``, which ignores keys typed into
inputs, and sends the command's trigger to the server. The commands are also
listed in the palette (Ctrl+K).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import viser

Key = Literal["space", "F", "P"]
"""The keys used here, a part of viser's ``HotkeyKey`` (its name is private)."""


@dataclass(frozen=True)
class Shortcut:
    """One key and what it does, as the command palette lists it."""

    key: Key
    label: str
    description: str
    icon: viser.IconName


PLAY_PAUSE = Shortcut(
    "space", "Play / pause", "Play or pause the animation", viser.Icon.PLAYER_PLAY
)
FRAME = Shortcut(
    "F",
    "Frame plan",
    "Turn the camera to the inspected plan from the side",
    viser.Icon.FOCUS_CENTERED,
)
PLAN = Shortcut("P", "Plan", "Plan the drop with the current controls", viser.Icon.ROCKET)
SHORTCUTS = (PLAY_PAUSE, FRAME, PLAN)


def key_name(shortcut: Shortcut) -> str:
    """The key as a button's hint names it: ``Space``, ``F``, ``P``."""
    return shortcut.key.capitalize()


def add_shortcuts(
    gui: viser.GuiApi, actions: dict[Shortcut, Callable[[], None]]
) -> list[viser.CommandHandle]:
    """Register each shortcut's command for every browser; return the handles."""
    handles = []
    for shortcut, action in actions.items():
        handle = gui.add_command(
            shortcut.label,
            description=shortcut.description,
            hotkey=shortcut.key,
            icon=shortcut.icon,
        )
        handle.on_trigger(_ignoring_event(action))
        handles.append(handle)
    return handles


def _ignoring_event(action: Callable[[], None]) -> Callable[[viser.CommandEvent], None]:
    def trigger(_: viser.CommandEvent) -> None:
        action()

    return trigger
