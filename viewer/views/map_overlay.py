"""The on-screen north arrow and scale bar: a small floating panel over the 3D view.

A label in the scene shrinks, hides behind the terrain or leaves the screen as
the camera moves; this panel stays in the corner of the view at any zoom. It
follows the camera: the arrow turns with the view's bearing, and the bar is a
round length at the distance of the point the camera looks at.
"""

from __future__ import annotations

import math
import threading

import numpy as np
import numpy.typing as npt
import viser

SCALE_BAR_MAX_PX = 120.0
UPDATE_PERIOD_S = 0.2
"""A camera drag sends dozens of updates a second; five redraws a second follow it."""


def view_bearing_deg(position: npt.ArrayLike, look_at: npt.ArrayLike) -> float:
    """The compass bearing the camera looks along (ENU, z up), in [0, 360)."""
    d = np.asarray(look_at, dtype=np.float64) - np.asarray(position, dtype=np.float64)
    if math.hypot(d[0], d[1]) < 1e-9:
        return 0.0  # Straight down: north up, as on a map.
    return math.degrees(math.atan2(d[0], d[1])) % 360.0


def metres_per_pixel(distance_m: float, fov_rad: float, image_height_px: int) -> float:
    """Ground metres one screen pixel spans at ``distance_m`` from a perspective camera."""
    return 2.0 * distance_m * math.tan(fov_rad / 2.0) / max(image_height_px, 1)


def scale_bar(m_per_px: float, max_px: float = SCALE_BAR_MAX_PX) -> tuple[float, float]:
    """The longest round length (1, 2 or 5 times a power of ten, metres) that fits in
    ``max_px``, and its length in pixels."""
    longest = m_per_px * max_px
    power = 10.0 ** math.floor(math.log10(longest))
    length = max(k * power for k in (1.0, 2.0, 5.0, 10.0) if k * power <= longest)
    return length, length / m_per_px


def overlay_html(bearing_deg: float, bar_m: float, bar_px: float) -> str:
    """The arrow (north turned by the view's bearing) and the bar, as inline SVG."""
    label = f"{bar_m:g} m" if bar_m >= 1 else f"{bar_m * 100:g} cm"
    return (
        '<div class="firedrop-map" style="display:flex;align-items:center;gap:10px;'
        'font-size:12px">'
        f'<svg class="firedrop-north" width="44" height="44" viewBox="-22 -22 44 44" '
        f'data-bearing="{bearing_deg:.0f}">'
        '<circle r="20" fill="white" fill-opacity="0.8" stroke="#555"/>'
        f'<g transform="rotate({-bearing_deg:.1f})">'
        '<polygon points="0,-17 6,2 0,-2 -6,2" fill="#c0392b"/>'
        '<polygon points="0,17 6,2 0,-2 -6,2" fill="#888"/>'
        '<text x="0" y="-19" text-anchor="middle" font-size="9" font-weight="bold" '
        'fill="#c0392b" dy="-1">N</text></g></svg>'
        f'<svg class="firedrop-scale" width="{bar_px + 8:.0f}" height="30" '
        f'data-metres="{bar_m:g}">'
        f'<rect x="4" y="16" width="{bar_px:.1f}" height="5" fill="#222"/>'
        f'<rect x="4" y="16" width="{bar_px / 2:.1f}" height="5" fill="#fff" stroke="#222"/>'
        f'<text x="4" y="12" font-size="11">{label}</text></svg>'
        '<span style="opacity:0.7">grid 10 m</span></div>'
    )


class MapOverlay:
    """Keeps the north arrow and scale bar true to the camera of the browser that moves it."""

    def __init__(self, server: viser.ViserServer) -> None:
        gui = server.gui
        self._lock = threading.Lock()
        self._latest: viser.CameraHandle | None = None
        self._timer: threading.Timer | None = None
        self.panel = gui.add_panel()
        with self.panel.add_tab("Map", viser.Icon.COMPASS):
            self.html = gui.add_html(overlay_html(0.0, 10.0, 100.0))
        self.panel.float(x=12, y=12, width=250, height=100)
        server.on_client_connect(self._follow)

    def _follow(self, client: viser.ClientHandle) -> None:
        client.camera.on_update(self._camera_moved)

    def _camera_moved(self, camera: viser.CameraHandle) -> None:
        """At most one redraw per :data:`UPDATE_PERIOD_S`, and always one for the last move."""
        with self._lock:
            self._latest = camera
            if self._timer is not None:
                return
            self._timer = threading.Timer(UPDATE_PERIOD_S, self._redraw)
            self._timer.daemon = True
            self._timer.start()

    def _redraw(self) -> None:
        with self._lock:
            camera, self._timer = self._latest, None
        if camera is not None:
            self.show(camera.position, camera.look_at, camera.fov, camera.image_height)

    def show(
        self, position: npt.ArrayLike, look_at: npt.ArrayLike, fov_rad: float, height_px: int
    ) -> None:
        """Redraw for a camera at ``position`` looking at ``look_at``."""
        distance = float(np.linalg.norm(np.asarray(look_at) - np.asarray(position)))
        bar_m, bar_px = scale_bar(metres_per_pixel(distance, fov_rad, height_px))
        self.html.content = overlay_html(view_bearing_deg(position, look_at), bar_m, bar_px)
