"""The scene's labels kept apart, and sizes kept visible, as the camera moves.

Every part that labels the scene (site, plans, safety) adds its labels here
(:meth:`LabelBoard.add`) instead of straight to viser, with a rank. The board follows
the camera of the browser that moved last (at most five layouts a second, and one for
the last move) and lays the labels out for it (:func:`viewer.geometry.labels.layout`):
each keeps its anchor or moves to a clear one, and a low-ranked label with no clear
place is hidden. Parts that keep a size on screen (the vehicle) are told the camera too.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import viser

from viewer.geometry.labels import Camera, Label, layout
from viewer.geometry.terrain import FloatArray

UPDATE_PERIOD_S = 0.2
"""A camera drag sends dozens of updates a second; five layouts a second follow it."""

RANK = {
    "stale": 100.0,
    "tag": 90.0,
    "abort_gate": 85.0,
    "release": 80.0,
    "failure_impact": 75.0,
    "target": 70.0,
    "entry": 65.0,
    "failsafe": 60.0,
    "flown": 58.0,
    "wind": 55.0,
    "obstacle": 52.0,
    "uphill": 50.0,
    "conventional": 45.0,
    "sortie_unplanned": 42.0,
    "sortie_drop": 40.0,
    "sortie_base": 35.0,
    "compass": 30.0,
    "contour": 20.0,
    "graticule": 12.0,
    "grid": 10.0,
}
"""Which label keeps its place when two collide: the plan's decision points first."""


@dataclass
class _Entry:
    handle: viser.LabelHandle
    label: Label
    frame: str | None


class LabelBoard:
    """The scene's labels, laid out for the latest camera."""

    def __init__(self, server: viser.ViserServer) -> None:
        self._server = server
        self._lock = threading.RLock()
        self._entries: dict[str, _Entry] = {}
        self._offsets: dict[str, FloatArray] = {}
        self._camera: Camera | None = None
        self._timer: threading.Timer | None = None
        self._followers: list[Callable[[Camera], None]] = []
        self.layouts = 0
        """How many layouts were applied (for the tests)."""
        server.on_client_connect(self._follow)

    def _follow(self, client: viser.ClientHandle) -> None:
        client.camera.on_update(self._camera_moved)

    def add(
        self,
        name: str,
        text: str,
        position_m: npt.ArrayLike,
        rank: str,
        anchor: str = "bottom-center",
        font_screen_scale: float = 1.0,
        frame: str | None = None,
    ) -> viser.LabelHandle:
        """A label at ``position_m`` (in ``frame``'s coordinates: a frame at a world offset
        set by :meth:`move_frame`, or the world), ranked by :data:`RANK` ``rank``."""
        position = np.asarray(position_m, dtype=np.float64)
        with self._lock:
            # Drawn again (a slider moved the wind): where the last layout put it, so the
            # next layout has nothing to send for it unless it must move.
            before = self._entries.get(name)
            placed = anchor if before is None else before.handle.anchor
            shown = True if before is None else bool(before.handle.visible)
        handle = self._server.scene.add_label(
            name,
            text,
            position=tuple(position),
            anchor=placed,  # type: ignore[arg-type]
            font_screen_scale=font_screen_scale,
            visible=shown,
        )
        label = Label(name, text, position, font_screen_scale, anchor, RANK[rank])
        with self._lock:
            self._entries[name] = _Entry(handle, label, frame)
        return handle

    def drop(self, prefix: str) -> None:
        """Forget the labels under ``prefix`` (removed from the scene by their part)."""
        with self._lock:
            for name in [n for n in self._entries if n == prefix or n.startswith(prefix + "/")]:
                del self._entries[name]

    def move_frame(self, frame: str, offset_m: npt.ArrayLike) -> None:
        """Where ``frame``'s origin is in the world (the plans' frames stand at the target)."""
        with self._lock:
            self._offsets[frame] = np.asarray(offset_m, dtype=np.float64)

    def follow(self, on_camera: Callable[[Camera], None]) -> None:
        """Call ``on_camera(camera)`` at each layout (a size kept on screen)."""
        self._followers.append(on_camera)

    def labels(self) -> list[Label]:
        """Every visible-able label in world coordinates."""
        with self._lock:
            return [
                Label(
                    e.label.name,
                    e.label.text,
                    e.label.position_m + self._offsets.get(e.frame or "", np.zeros(3)),
                    e.label.font_scale,
                    e.label.anchor,
                    e.label.priority,
                )
                for e in self._entries.values()
                if self._parents_shown(e.label.name)
            ]

    def _parents_shown(self, name: str) -> bool:
        """Whether every node above ``name`` is visible (a hidden ghost hides its label)."""
        parts = name.strip("/").split("/")[:-1]
        for k in range(1, len(parts) + 1):
            handle = self._server.scene.get_handle_by_name("/" + "/".join(parts[:k]))
            if handle is not None and not handle.visible:
                return False
        return True

    def relayout(self) -> None:
        """Lay the labels out again for the latest camera (none yet: nothing to do)."""
        with self._lock:
            camera = self._camera
            if camera is None:
                return
            chosen = layout(camera, self.labels())
            with self._server.atomic():
                for name, anchor in chosen.items():
                    entry = self._entries.get(name)
                    if entry is None:
                        continue
                    shown = anchor is not None
                    if entry.handle.visible != shown:
                        entry.handle.visible = shown
                    if anchor is not None and entry.handle.anchor != anchor:
                        entry.handle.anchor = anchor  # type: ignore[assignment]
            self.layouts += 1
        for on_camera in self._followers:
            on_camera(camera)

    def _camera_moved(self, camera: viser.CameraHandle) -> None:
        """At most one layout per :data:`UPDATE_PERIOD_S`, and always one for the last move."""
        if camera.image_height <= 0 or camera.image_width <= 0:
            return
        with self._lock:
            self._camera = Camera(
                np.asarray(camera.position, dtype=np.float64),
                np.asarray(camera.wxyz, dtype=np.float64),
                float(camera.fov),
                float(camera.image_width),
                float(camera.image_height),
            )
            if self._timer is not None:
                return
            self._timer = threading.Timer(UPDATE_PERIOD_S, self._due)
            self._timer.daemon = True
            self._timer.start()

    def _due(self) -> None:
        with self._lock:
            self._timer = None
        self.relayout()
