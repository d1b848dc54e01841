"""The Playback folder and the animation clock: play, pause, scrub and speed.

A background thread advances :class:`viewer.geometry.animation.Playback` at about
30 frames a second and asks for the vehicle's pose at each tick; the time
slider and the plots' now line follow a few times a second (each slider update
re-renders the whole panel, each now line resends five charts' data).
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

import viser

from viewer.geometry import animation
from viewer.geometry.trajectory import Trajectory
from viewer.panels.handles import set_value

log = logging.getLogger(__name__)

FRAME_PERIOD_S = 1.0 / 30.0
FOLLOW_PERIOD_S = 0.25
"""How often the slider and the plots' now line follow the clock: 4 Hz reads as motion."""
PLAYBACK_SPEEDS = ("0.25x", "0.5x", "1x", "2x", "4x")


class Player:
    """Plays the inspected plan: ``pose(t_s)`` is called for every frame and every scrub;
    ``follow(t_s)`` at most every :data:`FOLLOW_PERIOD_S`, once the time has moved
    (playing or scrubbed), and once more where it stops."""

    def __init__(
        self,
        gui: viser.GuiApi,
        pose: Callable[[float], None],
        follow: Callable[[float], None] = lambda t_s: None,
    ) -> None:
        self.playback = animation.Playback()
        self._pose = pose
        self._follow = follow
        self._loaded = False
        self._closed = threading.Event()
        self._followed_at = 0.0
        self._followed_s: float | None = None
        with gui.add_folder("Playback"):
            self.play_button = gui.add_button(
                "Play", icon=viser.Icon.PLAYER_PLAY, hint="Play or pause the animation (Space)"
            )
            self.play_button.on_click(lambda _: self.toggle())
            self.time_slider = gui.add_slider(
                "Time (s)", min=0.0, max=1.0, step=0.02, initial_value=0.0, disabled=True
            )
            self.time_slider.on_update(self._on_scrub)
            self.speed = gui.add_dropdown("Speed", PLAYBACK_SPEEDS, initial_value="1x")
            self.speed.on_update(lambda _: self._set_speed())
        self._clock = threading.Thread(target=self._run, name="firedrop-animation", daemon=True)

    def start(self) -> None:
        """Start the clock (once the scene it moves is built)."""
        self._clock.start()

    def load(self, trajectory: Trajectory) -> float:
        """Play a new plan from its start; return that time."""
        start_s = float(trajectory.t_s[0])
        self.playback.load(start_s, trajectory.duration_s)
        self.time_slider.min = start_s
        self.time_slider.max = round(float(trajectory.t_s[-1]), 2)
        self.time_slider.disabled = False
        self._loaded = True
        self._followed_s = None  # A new plan's charts need the line even at the same time.
        self._show_playing(True)
        return self.playback.time_s

    def toggle(self) -> None:
        """Play or pause; nothing plays before the first plan."""
        self._show_playing(not self.playback.playing and self._loaded)

    def _show_playing(self, playing: bool) -> None:
        self.playback.playing = playing
        self.play_button.label = "Pause" if playing else "Play"
        self.play_button.icon = viser.Icon.PLAYER_PAUSE if playing else viser.Icon.PLAYER_PLAY

    def _set_speed(self) -> None:
        self.playback.speed = float(self.speed.value.rstrip("x"))

    def _on_scrub(self, event: viser.GuiEvent) -> None:
        if event.client is None:
            return  # The clock moved the slider.
        if self.playback.playing:
            self.toggle()
        self._pose(self.playback.scrub(self.time_slider.value))

    def _run(self) -> None:
        last = time.monotonic()
        while not self._closed.wait(FRAME_PERIOD_S):
            now = time.monotonic()
            dt, last = now - last, now
            if not self._loaded:
                continue
            try:
                if self.playback.playing:
                    self._pose(self.playback.advance(dt))
                self._follow_clock(now)
            except Exception:
                # The scene may be torn down under us at shutdown.
                log.debug("animation frame skipped", exc_info=True)

    def _follow_clock(self, now: float) -> None:
        """The slider and ``follow`` catch up with the clock, a few times a second: the
        slider re-renders the whole panel, and a browser on a software renderer falls
        behind a 30 Hz stream of chart data."""
        t = self.playback.time_s
        if t == self._followed_s or now - self._followed_at < FOLLOW_PERIOD_S:
            return
        self._followed_at, self._followed_s = now, t
        if self.playback.playing:  # A scrub has put the slider there already.
            set_value(self.time_slider, round(t, 1))
        self._follow(t)

    def close(self) -> None:
        self._closed.set()
        if self._clock.is_alive():
            self._clock.join(timeout=2.0)
