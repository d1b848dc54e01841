"""The Site folder: a DEM and obstacles uploaded from the browser, the target picked on the DEM.

*Upload DEM (GeoTIFF)* stores the file on the service (``POST /v1/terrains``: its check,
the planner's reader, is the one check of a DEM, and its refusal is shown as it words
it), whose id the requests then name, and reads it here to draw it; the target starts at
the DEM's middle. *Plan over the DEM* switches between the DEM and the Environment
folder's plane. *Pick target on DEM*: the next click on the DEM's mesh moves the target
there (WGS84 shown). *Upload obstacles (GeoJSON)* checks the file against
``schemas.Obstacles`` and places it on the ground. Every refusal is said once: in the
folder's status and one notification.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any, Protocol

import pymap3d
import viser
from viser import uplot

import schemas
from viewer.geometry.site.graticule import GeoOrigin
from viewer.geometry.site.ground import intersect_ray
from viewer.geometry.site.profile import profile_of
from viewer.panels.controls import ControlPanel
from viewer.panels.handles import set_value
from viewer.plots.profile import profile_axes, profile_chart
from viewer.site import session
from viewer.site.features import Placed
from viewer.site.raster import Raster, SiteInputError, raster_centre, read_raster
from viewer.site.session import SiteGround
from viewer.site.view import DemView
from viewer.text.status import Tone, alert

DATUMS = ("as the file says", "egm96", "egm2008", "ellipsoid")
"""The DEM's vertical datum when the file does not say (SRTM: egm96, GLO-30: egm2008)."""


class TerrainService(Protocol):
    """What the Site folder asks of the service (FiredropClient.upload_terrain)."""

    def upload_terrain(
        self, tiff: bytes, vertical_datum: str | None = None, name: str | None = None
    ) -> schemas.TerrainInfo: ...

    def terrain(self, terrain_id: str) -> schemas.TerrainInfo: ...

    def terrain_file(self, terrain_id: str) -> bytes: ...


class SitePanel:
    """The Site folder and the site it loaded; ``on_change(field)`` as an operator's edit."""

    def __init__(
        self,
        server: viser.ViserServer,
        client: TerrainService,
        controls: ControlPanel,
        view: DemView,
        notify: Callable[[str, Tone], None],
        on_change: Callable[[str], None],
        profile_folder: viser.GuiFolderHandle | None = None,
    ) -> None:
        self._server, self._client, self._controls = server, client, controls
        self._profile_folder = profile_folder
        self.profile: viser.GuiUplotHandle | None = None
        """The terrain profile chart of the inspected plan over the DEM."""
        self._view, self._notify, self._on_change = view, notify, on_change
        self._lock = threading.RLock()
        self.dem: Raster | None = None
        self.info: schemas.TerrainInfo | None = None
        self.site: SiteGround | None = None
        self.obstacles: schemas.Obstacles | None = None
        self.placed: Placed | None = None
        self.clearances: list[schemas.ObstacleClearance] | None = None
        gui = server.gui
        self.folder = gui.add_folder("Site (DEM and obstacles)", expand_by_default=False)
        with self.folder:
            self.datum = gui.add_dropdown("DEM vertical datum", DATUMS, initial_value="egm96")
            self.dem_button = gui.add_upload_button(
                "Upload DEM (GeoTIFF)", icon=viser.Icon.UPLOAD, mime_type="image/tiff"
            )
            self.use_dem = gui.add_checkbox("Plan over the DEM", False, disabled=True)
            self.pick_button = gui.add_button("Pick target on DEM", disabled=True)
            self.target_text = gui.add_text("Target (WGS84)", "", disabled=True)
            self.obstacles_button = gui.add_upload_button(
                "Upload obstacles (GeoJSON)",
                icon=viser.Icon.UPLOAD,
                mime_type="application/geo+json",
            )
            self.clear_button = gui.add_button("Clear obstacles", disabled=True)
            self.status = gui.add_html("")
        self.dem_button.on_upload(lambda _: self._load_dem())
        self.obstacles_button.on_upload(lambda _: self._load_obstacles())
        self.use_dem.on_update(lambda _: self._toggle())
        self.pick_button.on_click(lambda _: self._start_pick())
        self.clear_button.on_click(lambda _: self.set_obstacles(None))

    @property
    def active(self) -> bool:
        """Whether requests plan over the DEM."""
        return self.site is not None and self.info is not None and bool(self.use_dem.value)

    def request_fields(self, fields: dict[str, Any]) -> dict[str, Any]:
        """A request's fields with the DEM and obstacles (the controls' hook)."""
        # The lock guards the panel's state only: no GUI call is made under it (a GUI
        # callback of another thread may hold the app's lock and wait for this one).
        with self._lock:
            active, info, site, obstacles = self.active, self.info, self.site, self.obstacles
        if not active:
            return session.over_dem(fields, None, None, obstacles)
        assert info is not None and site is not None
        return session.over_dem(fields, info, site.origin, obstacles)

    def _say(self, text: str, tone: Tone) -> None:
        self.status.content = alert(text, tone)
        if tone == "error":
            self._notify(text, tone)

    def _load_dem(self) -> None:
        upload = self.dem_button.value
        self.load_dem(upload.content, upload.name)

    def load_dem(self, content: bytes, name: str) -> None:
        """Store a GeoTIFF on the service (its check is the one check of a DEM), then read
        it to draw and plan over it (an upload, or a test)."""
        datum = None if self.datum.value == DATUMS[0] else self.datum.value
        try:
            info = self._client.upload_terrain(content, datum, name=name[:80] or None)
        except Exception as exc:  # the client's PlanningError, in the service's words
            self._say(f"The service refused the DEM {name}: {exc}", "error")
            return
        self._show_dem(info, content, name, f"DEM {name} stored as {info.id[:8]}")

    def _show_dem(self, info: schemas.TerrainInfo, content: bytes, name: str, said: str) -> bool:
        """Draw the stored DEM ``info`` (its file ``content``) and plan over it; whether it
        could be read."""
        try:
            dem = read_raster(content, name)
            lat, lon = raster_centre(dem)
            site = session.site_about(dem, lat, lon, self._half_m())
        except SiteInputError as exc:
            self._say(f"DEM not drawn: {exc}", "error")
            return False
        with self._lock:
            self.dem, self.info = dem, info
        self.use_dem.disabled = self.pick_button.disabled = False
        self._place(site)
        self._say(f"{said}: {info.crs.name}.", "info")
        if self.use_dem.value:
            self._toggle()
        else:
            set_value(self.use_dem, True)  # its callback toggles
        return True

    def load_scenario_site(self, request: schemas.PlanRequest) -> str | None:
        """Put a loaded scenario's site in place: its DEM (read back from the service by its
        id), its target on it, its obstacles. Returns why not, or None.

        A scenario whose DEM or obstacles cannot be put in place is not loaded: planned
        without them it would be another plan than the file's."""
        environment = request.environment
        dem_id, obstacles = environment.terrain.dem_id, environment.obstacles
        if dem_id is not None:
            why = self._use_stored_dem(dem_id)
            if why is not None:
                return why
            if request.target is None:  # the schema refuses a DEM without a WGS84 target
                return "it plans over a DEM but names no WGS84 target"
            self.pick_to(request.target.lat_deg, request.target.lon_deg)
        elif self.active:
            set_value(self.use_dem, False)  # its callback brings the plane back
        if obstacles is None:
            if self.obstacles is not None:
                self.set_obstacles(None)
            return None
        if self.site is None:
            return (
                f"its {len(obstacles.features)} obstacles stand on no DEM the viewer has; "
                "upload the DEM they stand on in the Site folder, then load it again"
            )
        self.set_obstacles(obstacles, "the scenario")
        if self.obstacles is None:
            return "its obstacles could not be placed on the DEM (the Site folder says why)"
        return None

    def _use_stored_dem(self, dem_id: str) -> str | None:
        """The stored DEM ``dem_id`` drawn and planned over (fetched unless it is the one
        shown), or why not."""
        with self._lock:
            shown = self.info
        if shown is not None and shown.id == dem_id:
            if not self.use_dem.value:
                set_value(self.use_dem, True)  # its callback toggles
            return None
        try:
            info = self._client.terrain(dem_id)
            content = self._client.terrain_file(dem_id)
        except Exception as exc:  # the client's PlanningError, in the service's words
            return (
                f"its DEM {dem_id[:8]} could not be read from the service ({exc}); upload "
                "that GeoTIFF in the Site folder, pick the target, and plan from there"
            )
        name = info.name or f"terrain-{dem_id[:8]}"
        if not self._show_dem(info, content, name, f"DEM {name} ({dem_id[:8]}) from the service"):
            return "its DEM could not be drawn (the Site folder says why)"
        return None

    def _half_m(self) -> float:
        v = self._controls.values()
        return max(300.0, 1.5 * v.start_distance_m + 100.0)

    def _place(self, site: SiteGround) -> None:
        """The target (and the frame) at ``site``'s origin, its ground and obstacles drawn."""
        with self._lock:
            self.site = site
        o = site.origin
        set_value(self.target_text, f"{o.lat_deg:.6f}, {o.lon_deg:.6f}")
        self._view.show(site)
        self._place_obstacles()

    def _toggle(self) -> None:
        """DEM on: the site's origin is the target and the plane level (the schema refuses
        both); off: the plane is back."""
        with self._lock:
            active, site = self.active, self.site
        if active:
            assert site is not None
            o = site.origin
            self._controls.set(
                geodetic=True,
                site_lat_deg=o.lat_deg,
                site_lon_deg=o.lon_deg,
                site_alt_m=round(o.h_ellipsoid_m, 1),
                target_east_m=0.0,
                target_north_m=0.0,
                grade_percent=0.0,
            )
            self._view.show(site)
            self._place_obstacles()
        else:
            self._view.hide()
            self._show_profile(None, 0.0)
        # The plane's slope went to level (or the plane is back): the site redraws, and a
        # plan on screen is re-planned or marked stale.
        self._on_change("grade_percent")

    def _start_pick(self) -> None:
        self.pick_button.disabled = True
        self._say("Click the DEM in the 3D view to place the target.", "info")
        self._server.scene.on_click()(self._pick)

    def _pick(self, event: viser.SceneClickEvent) -> None:
        with self._lock:
            site, dem = self.site, self.dem
            if site is None or dem is None:
                return
            hit = intersect_ray(site.ground, event.ray_origin, event.ray_direction)
        if hit is None:
            return  # The sky, or off the DEM: keep waiting.
        self.pick_to(*self._geodetic(site.origin, hit))

    def pick_to(self, lat_deg: float, lon_deg: float) -> None:
        """Move the target to WGS84 (lat, lon) on the DEM (a click, or a test)."""
        with self._lock:
            dem = self.dem
        assert dem is not None
        try:
            site = session.site_about(dem, lat_deg, lon_deg, self._half_m())
        except SiteInputError as exc:
            self._say(f"Target not moved: {exc}", "error")
            return
        self._server.scene.remove_click_callback(self._pick)
        self.pick_button.disabled = False
        self._place(site)
        self._say(f"Target at {lat_deg:.6f}, {lon_deg:.6f} (WGS84).", "info")
        self._toggle()

    def move_by(self, east_m: float, north_m: float) -> None:
        """Move the target by an ENU offset from where it stands (the Target folder's)."""
        with self._lock:
            if self.site is None:
                return
            origin = self.site.origin
        self.pick_to(*self._geodetic(origin, (east_m, north_m, 0.0)))

    @staticmethod
    def _geodetic(origin: GeoOrigin, hit) -> tuple[float, float]:
        lat, lon, _ = pymap3d.enu2geodetic(
            hit[0], hit[1], hit[2], origin.lat_deg, origin.lon_deg, origin.h_ellipsoid_m
        )
        return float(lat), float(lon)

    def _load_obstacles(self) -> None:
        upload = self.obstacles_button.value
        self.load_obstacles(upload.content, upload.name)

    def load_obstacles(self, content: bytes, name: str) -> None:
        """Check a GeoJSON and place it on the DEM (an upload, or a test)."""
        try:
            obstacles = session.read_obstacles_file(content, name)
        except SiteInputError as exc:
            self._say(f"Obstacles not loaded: {exc}", "error")
            return
        if self.site is None:
            self._say("Obstacles not loaded: upload the DEM they stand on first.", "error")
            return
        self.set_obstacles(obstacles, name)

    def set_obstacles(self, obstacles: schemas.Obstacles | None, name: str = "") -> None:
        """Place ``obstacles`` on the site (None: clear them) and re-plan as an edit."""
        with self._lock:
            self.obstacles, self.clearances = obstacles, None
        self.clear_button.disabled = obstacles is None
        if not self._place_obstacles():
            with self._lock:
                self.obstacles = None
            return
        if obstacles is not None:
            self._say(f"{len(obstacles.features)} obstacles from {name or 'the file'}.", "info")
        self._on_change("site_lat_deg")

    def _place_obstacles(self) -> bool:
        """Draw the obstacles on the ground (the service checks them with each plan)."""
        with self._lock:
            obstacles, site, clearances = self.obstacles, self.site, self.clearances
        placed, placed_ok = None, True
        try:
            if obstacles is not None and site is not None:
                placed = session.obstacles_about(obstacles, site)
        except ValueError as exc:  # a ring shapely cannot make a polygon of
            self._say(f"Obstacles not loaded: {exc}", "error")
            placed_ok = False
        with self._lock:
            self.placed = placed
        self._view.show_obstacles(placed, clearances if placed is not None else None)
        return placed_ok

    def show_plan(self, plan: schemas.Plan | None, path_m, min_clearance_m: float) -> None:
        """The inspected plan over the site: its clearance floor and obstacle clearances."""
        with self._lock:
            active = self.active
            if active:
                self.clearances = None if plan is None else plan.obstacles
            placed, clearances = self.placed, self.clearances
        if not active:
            self._show_profile(None, min_clearance_m)
            return
        self._view.show_band(path_m, min_clearance_m)
        self._view.show_obstacles(placed, clearances)
        self._show_profile(path_m, min_clearance_m)

    def _show_profile(self, path_m, min_clearance_m: float) -> None:
        """The terrain profile chart under the plan's charts (none off the DEM)."""
        if self.profile is not None:
            self.profile.remove()
            self.profile = None
        site = self.site
        if path_m is None or site is None or self._profile_folder is None:
            return
        chart = profile_chart(profile_of(path_m, site.ground, min_clearance_m), min_clearance_m)
        with self._profile_folder:
            self.profile = self._server.gui.add_uplot(
                data=chart.data,
                series=chart.series,
                title=chart.title,
                axes=profile_axes(),
                scales={"x": uplot.Scale(time=False)},
                legend={"live": False},
                aspect=1.6,
            )
