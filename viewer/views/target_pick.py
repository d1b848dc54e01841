"""Placing the target by clicking the terrain in the 3D view."""

from __future__ import annotations

from collections.abc import Callable

import viser

from viewer.geometry import terrain
from viewer.panels.controls import ControlPanel
from viewer.text.status import Tone
from viewer.views.site import site_gradient


class TargetPicker:
    """The Pick target button: the next click on the terrain moves the target there.

    ``say(text, tone)`` tells the operator what to do and where the target went;
    ``on_moved(field)`` reports the move like an operator's edit of ``field``.
    """

    def __init__(
        self,
        server: viser.ViserServer,
        controls: ControlPanel,
        say: Callable[[str, Tone], None],
        on_moved: Callable[[str], None],
    ) -> None:
        self._server = server
        self._controls = controls
        self._say = say
        self._on_moved = on_moved
        controls.pick_button.on_click(self._start)

    def _start(self, _: viser.GuiEvent) -> None:
        self._controls.pick_button.disabled = True
        self._say("Click the terrain in the 3D view to place the target.", "info")
        self._server.scene.on_click()(self._place)

    def _place(self, event: viser.SceneClickEvent) -> None:
        v = self._controls.values()
        hit = terrain.intersect_ray(site_gradient(v), event.ray_origin, event.ray_direction)
        if hit is None:
            return  # Clicked the sky: keep waiting for the terrain.
        self._server.scene.remove_click_callback(self._place)
        self._controls.pick_button.disabled = False
        self._controls.set(
            target_east_m=round(float(hit[0]), 1), target_north_m=round(float(hit[1]), 1)
        )
        self._say(f"Target at east {hit[0]:.1f} m, north {hit[1]:.1f} m.", "info")
        self._on_moved("target_east_m")
