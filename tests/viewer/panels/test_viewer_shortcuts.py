"""viewer.panels.shortcuts: each key is a viser command with its hotkey, and pressing it acts."""

from __future__ import annotations

from viewer.panels import shortcuts


class RecordingGui:
    """What viser's GuiApi.add_command receives, and the trigger it is given."""

    def __init__(self) -> None:
        self.commands: dict[str, dict] = {}

    def add_command(self, label, **options):
        gui = self

        class Handle:
            def on_trigger(self, callback):
                gui.commands[label]["trigger"] = callback

        self.commands[label] = dict(options)
        return Handle()


def test_space_f_and_p_are_registered_with_their_hotkeys_and_act_when_pressed():
    gui = RecordingGui()
    pressed: list[str] = []
    actions = {s: (lambda name=s.label: pressed.append(name)) for s in shortcuts.SHORTCUTS}
    handles = shortcuts.add_shortcuts(gui, actions)  # type: ignore[arg-type]
    assert len(handles) == 3
    assert {label: c["hotkey"] for label, c in gui.commands.items()} == {
        "Play / pause": "space",
        "Frame plan": "F",
        "Plan": "P",
    }
    for label in ("Plan", "Play / pause", "Frame plan"):
        gui.commands[label]["trigger"](object())  # the CommandEvent viser passes
    assert pressed == ["Plan", "Play / pause", "Frame plan"]
    assert [shortcuts.key_name(s) for s in shortcuts.SHORTCUTS] == ["Space", "F", "P"]


def test_a_real_server_takes_the_commands(viser_server):
    handles = shortcuts.add_shortcuts(viser_server.gui, {shortcuts.PLAN: lambda: None})
    assert [(h.label, h.hotkey, h.modifier) for h in handles] == [("Plan", "P", None)]
