"""The operator viewer: its parts wired together, and :func:`run`.

The viewer is a client of the planning service, like a ground station: every
plan comes from ``POST /v1/plans`` (or ``/v1/plans/{id}/replan`` when only the
wind changed) through :class:`firedrop.client.FiredropClient`. Each part is an
object of one idea in its own module; :class:`ViewerApp` builds them in the
order the GUI shows them and routes the operator's changes between them.

Scene tree (site frame, ENU, z up):

* ``/site/...`` terrain, grid, compass, uphill arrow, target, fire ring, wind
  (:mod:`viewer.views.site`).
* ``/plans/planN/...`` the plans chosen (inspected, A and B), in a frame at the target
  (:mod:`viewer.views.plans`).
* ``/anim/...`` the multicopter and the falling payload, in a frame at the target
  (:mod:`viewer.views.vehicle`).
* ``/risk/...`` the inspected plan's landing ellipses, clearance band and sampled
  flights, in a frame at the target (:mod:`viewer.views.risk`).
* ``/safety/...`` the inspected plan's stuck-payload branch, fire plume and conventional
  ghost, in a frame at the target (:mod:`viewer.views.safety`).
* ``/sortie/...`` a sortie's fire line, numbered drops, bases and routes, in the site
  frame (:mod:`viewer.sortie.view`); a drop opens in the plan view as any plan.

Every label goes through one :class:`viewer.views.labels.LabelBoard`, which lays them out
without overlap for the camera and keeps the vehicle a visible size.

State that cannot lie: whether the plan on screen is for the current inputs is worked
out from the two (:meth:`ViewerApp.stale_reason`) after every change, plan and refusal;
a plan that is not is greyed, says so, and cannot be exported until they match again.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import logging
import os
import signal
import threading
import time
from typing import Any, Protocol

import viser

import schemas
from firedrop.client import FiredropClient
from viewer.geometry.sortie import SiteOrigin
from viewer.geometry.terrain import FloatArray
from viewer.geometry.trajectory import Trajectory
from viewer.panels.compare import ComparePanel
from viewer.panels.controls import ControlPanel, ControlValues
from viewer.panels.envelope_note import ENVELOPE_FIELDS, EnvelopeNote
from viewer.panels.exports import ExportPanel
from viewer.panels.plan import PlanPanel
from viewer.panels.plan_list import PlanList
from viewer.panels.planning import REPLAN_QUIET_S, Planning, PlanningService, Trigger
from viewer.panels.player import Player
from viewer.panels.results import ResultPanel
from viewer.panels.scenario import ScenarioPanel, values_from_request
from viewer.panels.shortcuts import FRAME, PLAN, PLAY_PAUSE, add_shortcuts
from viewer.session.fields import change_names, changed_paths, controls_of
from viewer.session.flights import FlightService, latest_flight
from viewer.session.history import KeptPlan, PlanHistory
from viewer.session.replanning import change_kind
from viewer.session.solvers import SolverWatch
from viewer.session.sorties import SortieService
from viewer.site.panel import SitePanel, TerrainService
from viewer.site.view import DemView
from viewer.sortie.panel import SortiePanel
from viewer.sortie.request import site_of
from viewer.sortie.view import SortieView
from viewer.text.status import Tone
from viewer.views import camera
from viewer.views.flown import FlownView
from viewer.views.labels import LabelBoard
from viewer.views.map_overlay import MapOverlay
from viewer.views.plans import PlanView, plan_color
from viewer.views.risk import RiskView
from viewer.views.safety import SafetyView
from viewer.views.site import SITE_FIELDS, SiteView, site_gradient, target_point
from viewer.views.target_pick import TargetPicker
from viewer.views.vehicle import VehicleView

SITE_ORIGIN_FIELDS = frozenset({"geodetic", "site_lat_deg", "site_lon_deg", "site_alt_m"})
"""Fields that move the site frame, in which a sortie is drawn."""
LOCAL_TARGET_FIELDS = frozenset({"target_east_m", "target_north_m"})
"""A plan is relative to the target: on a local site, moving it needs no new plan."""


class ViewerService(PlanningService, SortieService, FlightService, TerrainService, Protocol):
    """What the viewer asks of the service: plans, sorties, flights, DEMs (FiredropClient)."""


def configure_scene(server: viser.ViserServer) -> None:
    """Up is +z, the theme, and a first camera on the target from the south-west."""
    server.scene.set_up_direction("+z")
    # Shadows cost more than anything else on a software renderer (the
    # browser tests, and many ground-station laptops) and say little here.
    # So does image-based lighting: it halves the frame rate of the animation.
    server.scene.configure_default_lights(cast_shadow=False)
    server.scene.configure_environment_map(None)
    server.gui.configure_theme(brand_color=(200, 60, 20), show_logo=False)
    server.gui.set_panel_label("firedrop")
    server.initial_camera.position = (-55.0, -75.0, 55.0)
    server.initial_camera.look_at = (0.0, 0.0, 8.0)


class ViewerApp:
    """One viewer: a viser server, a service client, and the parts between them."""

    def __init__(
        self,
        server: viser.ViserServer,
        client: ViewerService,
        replan_quiet_s: float = REPLAN_QUIET_S,
    ) -> None:
        self.server = server
        self.client = client
        self.history = PlanHistory()
        self.active: KeptPlan | None = None
        """The inspected plan: the summary, plots and animation show it."""
        self._lock = threading.RLock()
        configure_scene(server)
        gui = server.gui

        # The left panel, top to bottom, then the right one.
        self.plan_panel = PlanPanel(gui, server)
        self.player = Player(gui, pose=self._pose, follow=self._follow_time)
        self.controls = ControlPanel(gui)
        self._build_scenario_panel()
        self.plan_list = PlanList(gui, self.history, self.inspect)
        with self.plan_list.folder:
            self.compare = ComparePanel(server, self.history)
        for choice in (self.compare.a, self.compare.b):
            choice.on_update(lambda _: self._compare_changed())
        self.exports = ExportPanel(gui, client, self.plan_panel.set_status)
        self.results = ResultPanel(server, self.compare)
        self.risk = RiskView(server, self.results.risk_box)
        with self.controls.payload_folder:
            self.envelope = EnvelopeNote(gui, client)
        self.labels = LabelBoard(server)
        with self.controls.safety_folder:
            self.safety = SafetyView(server, self.labels)

        # The scene.
        self.map_overlay = MapOverlay(server)
        self.vehicle = VehicleView(server, self._lock)
        self.labels.follow(self.vehicle.fit_to)
        self.plans = PlanView(server, self.labels)
        self.flown = FlownView(server, self.results.flight_box, self.labels)
        self._build_sortie_view()
        self.site = SiteView(server, on_target_moved=self._follow_target, board=self.labels)
        self.stale: str | None = None
        """Why the plan on screen is not for the current inputs (None: it is)."""
        self.picker = TargetPicker(
            server, self.controls, self.plan_panel.set_status, self.on_control_change
        )
        self._build_site_panel()

        self.planning = Planning(
            client,
            self.history,
            self.controls,
            self.plan_panel,
            self._show_new_plan,
            self._refused,
            replan_quiet_s,
            on_current=self._current,
        )
        self.planning.shown = lambda: self.active or self.history.latest
        self.plan_panel.plan_button.on_click(lambda _: self.request_plan("button"))
        self.plan_panel.frame_button.on_click(lambda _: self.frame())
        self.plan_panel.frame_release_button.on_click(lambda _: self.frame(release_zone=True))
        self.controls.on_change(self.on_control_change)
        # Looked up when pressed (not bound now), so the methods are the app's at that time.
        self.shortcuts = add_shortcuts(
            gui,
            {
                PLAY_PAUSE: lambda: self.player.toggle(),
                FRAME: lambda: self.frame(),
                PLAN: self._plan_key,
            },
        )
        self.envelope.request(self.controls)
        self._draw_site(self.controls.values())
        self.player.start()
        self.solvers = SolverWatch(client, self.plan_panel.set_solvers)

    # What the operator does.

    def request_plan(self, trigger: Trigger) -> None:
        """Queue a plan of the current controls: at once for the button, debounced otherwise."""
        self.planning.request(trigger)

    def _plan_key(self) -> None:
        """P plans as the button would: not while the button is disabled (a plan under way)."""
        if not self.plan_panel.plan_button.disabled:
            self.request_plan("button")

    def on_control_change(self, field: str) -> None:
        """After the operator changed ``field``: redraw the site, re-plan in the background."""
        values = self.controls.values()
        if field in LOCAL_TARGET_FIELDS and self.site_panel.active:
            # Over a DEM the target is the site's origin: an East/North typed, or a click on
            # the plane's picker, moves it there on the DEM (and reports back here).
            self.site_panel.move_by(values.target_east_m, values.target_north_m)
            return
        if field in ENVELOPE_FIELDS:
            self.envelope.request(self.controls)
        if field in SITE_FIELDS:
            self._draw_site(values)
        if field in SITE_ORIGIN_FIELDS:
            self._draw_sortie()
        planning = (
            not (field in LOCAL_TARGET_FIELDS and not values.geodetic)
            and self.history.latest is not None
            and self.plan_panel.auto_replan.value
        )
        if planning:
            # The change plans: its plan (or its refusal, which marks the plan stale) is
            # on its way. Meanwhile only the export goes off: redrawing the scene and the
            # summary at every step of a drag would slow a software renderer's mouse
            # events into "rests", each a re-plan of its own.
            self.request_plan("change")
            self.exports.set_stale(self.stale_reason() is not None)
        else:
            self.refresh_staleness()

    def inspect(self, kept: KeptPlan) -> None:
        """Make ``kept`` the plan the summary, plots and animation show."""
        with self._lock:
            self.active = kept
            self.stale = self.stale_reason()
            target = target_point(self.controls.values())
            # The verdict and figures first: on a slow browser they read before the scene
            # and the charts have drawn.
            self.results.mark(kept.plan, self.stale)
            self.exports.show(kept.plan, stale=self.stale is not None)
            self._draw_plans(target)
            self.risk.show(kept.plan, target)
            self.safety.show(kept.plan, target)
            self._show_on_site(kept.plan, target)
            self.flown.clear()
            self.results.show_charts(kept.plan)
            start_s = self.player.load(self.vehicle.show(kept.plan))
            self.plan_panel.frame_button.disabled = False
            self.plan_panel.frame_release_button.disabled = False
            self._pose(start_s)
        self.labels.relayout()
        self._fetch_flight(kept)

    def _fetch_flight(self, kept: KeptPlan) -> None:
        """The plan's latest flight from the service, drawn over it once it has come."""
        if kept.plan.id is None:
            return

        def fetch() -> None:
            try:
                flight, count = latest_flight(self.client, str(kept.plan.id))
                note = None
            except Exception as exc:  # the client's PlanningError, as the service worded it
                flight, count, note = None, 0, f"Flights not read: {exc}"
            with self._lock:
                if self.active is not kept:
                    return  # Another plan is inspected by now.
                target = target_point(self.controls.values())
                self.flown.show(kept.plan, flight, target, count, note)
            self.labels.relayout()

        threading.Thread(target=fetch, name="firedrop-flights", daemon=True).start()

    def shown_plans(self) -> list[KeptPlan]:
        """The plans the scene draws: the inspected one, then Compare's A and B."""
        pair = self.compare.chosen()
        chosen = [self.active, *(pair or ())]
        return list({k.key: k for k in chosen if k is not None}.values())

    def _draw_plans(self, target: FloatArray) -> None:
        """The chosen plans, the inspected one bold (grey when stale), A and B tagged; the
        rest only listed; and their legend."""
        pair = self.compare.chosen()
        tags = {} if pair is None else {pair[0].key: "A", pair[1].key: "B"}
        shown = self.shown_plans()
        self.plans.keep_only(shown)
        for kept in shown:
            inspected = kept is self.active
            self.plans.draw(
                kept,
                emphasised=inspected,
                target=target,
                tag=tags.get(kept.key),
                stale=inspected and self.stale is not None,
            )
        drawn = {k.key for k in shown}
        self.plan_list.show(drawn, None if self.active is None else self.active.key)
        self.results.show_plans(
            [(plan_color(k), k.label, tags.get(k.key), k is self.active) for k in shown]
        )

    def _compare_changed(self) -> None:
        with self._lock:
            if self.active is not None:
                self._draw_plans(target_point(self.controls.values()))
        self.labels.relayout()

    # Whether the plan on screen is for the current inputs.

    def stale_reason(self) -> str | None:
        """Why the inspected plan is not for the current inputs, or None when it is."""
        if self.active is None:
            return None
        try:
            current = self.controls.request()
        except ValueError:  # pydantic's ValidationError: the status says which field
            return "the inputs make no valid request (the status says which field)"
        if change_kind(self.active.sent, current) == "none":
            return None
        return f"changed since it was planned: {change_names(self.active.sent, current)}"

    def refresh_staleness(self) -> None:
        """Mark the plan on screen stale or current, as the inputs and it now stand: the
        summary greyed with why, the export off, the path grey and labelled."""
        with self._lock:
            if self.active is None:
                return
            stale = self.stale_reason()
            self.exports.set_stale(stale is not None)  # (a pending change may have set it)
            if stale == self.stale:
                return
            redraw = (stale is None) != (self.stale is None)
            self.stale = stale
            self.results.mark(self.active.plan, stale)
            if redraw:
                self._draw_plans(target_point(self.controls.values()))
        if redraw:
            self.labels.relayout()

    def _refused(self, message: str, paths: list[str]) -> None:
        """The inputs did not plan: say so where the operator looks (a notification), mark
        the controls the refusal names (else those changed since the plan on screen), and
        grey the plan on screen."""
        fields = controls_of(paths)
        if not fields and self.active is not None:
            try:
                changed = changed_paths(self.active.sent, self.controls.request())
            except ValueError:
                changed = []
            fields = controls_of(changed)
        self.controls.highlight(fields, message)
        tone: Tone = "warning" if message.startswith("No drop planned") else "error"
        self.plan_panel.notify(message, tone)
        self.refresh_staleness()

    def _current(self) -> None:
        """The inputs are those of the plan on screen again: nothing is refused any more."""
        self.controls.clear_highlight()
        self.plan_panel.clear_notice()
        self.refresh_staleness()

    def frame(self, release_zone: bool = False) -> None:
        """Point every camera at the inspected plan from the side, as in the paper's Fig. 3
        (``release_zone``: at its release zone, close)."""
        if self.active is not None:
            values = self.controls.values()
            camera.frame_plan(
                self.server,
                self.active.plan,
                target_point(values),
                site_gradient(values),
                release_zone,
            )

    # Sorties.

    def _build_sortie_view(self) -> None:
        """The Sortie folder and tab, and ``/sortie`` in the scene."""
        self.sortie = SortiePanel(
            self.server,
            self.results.sortie_tab,
            self.client,
            self.controls,
            self._sortie_shown,
            self._open_drop,
            self.plan_panel.set_status,
        )
        self.sortie_plans: dict[str, schemas.Plan] = {}
        """The shown sortie's drops' plans, by id."""
        self.sortie_view = SortieView(self.server, self.labels)
        self.sortie.show_box.on_update(
            lambda _: self.sortie_view.set_visible(self.sortie.show_box.value)
        )
        self.sortie.frame_button.on_click(lambda _: self.sortie_view.frame())

    def _sortie_shown(self, sortie: schemas.Sortie, plans: dict[str, schemas.Plan]) -> None:
        """On the sortie's worker: the site becomes the sortie's (its frame, wind and
        slope), the sortie is drawn on it and framed; the plan on screen, if any, is marked
        as not for these inputs."""
        with self._lock:
            self.sortie_plans = dict(plans)
            self.controls.set(**site_of(sortie))
            self._draw_site(self.controls.values())
            self._draw_sortie()
            self.sortie_view.frame()
        self.refresh_staleness()

    def _draw_sortie(self) -> None:
        sortie = self.sortie.sortie
        if sortie is None:
            return
        values = self.controls.values()
        site = SiteOrigin(values.site_lat_deg, values.site_lon_deg, values.site_alt_m)
        with self._lock:
            self.sortie_view.draw(sortie, self.sortie_plans, site)

    def _open_drop(self, drop: schemas.SortieDrop) -> None:
        """Drop ``drop`` in the plan view: its plan fetched (``GET /v1/plans/{plan_id}``),
        the controls set to its request (the site at its target), kept and inspected as
        any plan; the sortie drawn again about the new site origin."""
        assert drop.plan_id is not None
        threading.Thread(
            target=self._fetch_and_open, args=(drop,), name="firedrop-open-drop", daemon=True
        ).start()

    def _fetch_and_open(self, drop: schemas.SortieDrop) -> None:
        assert drop.plan_id is not None
        try:
            plan = self.client.get_plan(drop.plan_id)
        except Exception as exc:  # the client's PlanningError, as the service worded it
            self.plan_panel.set_status(f"Drop {drop.index} not opened: {exc}", "error")
            return
        with self._lock:
            values, carried = values_from_request(plan.request, self.controls.values())
            if values.site_alt_m is None:  # a DEM site: the plan's heights are the DEM's
                values = dataclasses.replace(values, site_alt_m=0.0)
            self.controls.load(values, carried)
            self.sortie_plans[drop.plan_id] = plan
            kept, evicted = self.history.add(plan, self.controls.request())
            self._draw_site(self.controls.values())
            self._draw_sortie()
            self._show_new_plan(kept, evicted, frame=True)
        self.plan_panel.set_status(
            f"Drop {drop.index} ({drop.vehicle}, trip {drop.trip}) opened: plan {plan.id}", "info"
        )

    # The parts' callbacks.

    def _show_new_plan(self, kept: KeptPlan, evicted: list[KeptPlan], frame: bool) -> None:
        """On the planning worker: a new plan joins the list, the comparison and the scene."""
        self.controls.clear_highlight()
        self.plan_panel.clear_notice()
        with self._lock:
            for old in evicted:
                self.plans.remove(old)
            self.plan_list.add(kept)
            labels = self.history.labels()
            self.compare.offer(
                labels, a=labels[-2] if len(labels) > 1 else labels[-1], b=kept.label
            )
            self.inspect(kept)
            self.compare.refresh()
            if frame:
                self.frame()

    def _scenario_loaded(self) -> None:
        """A loaded scenario: redraw the site and the envelope, and plan it at once."""
        self._draw_site(self.controls.values())
        self.envelope.request(self.controls)
        self.request_plan("button")

    def _draw_site(self, values: ControlValues) -> None:
        with self._lock:
            self.site.draw(values)
        self.labels.relayout()

    def _build_scenario_panel(self) -> None:
        """Save and load scenario files; a loaded one's DEM and obstacles go to the Site
        folder (built later: looked up when a file is loaded)."""
        with self.controls.scenario_folder:
            self.scenario = ScenarioPanel(
                self.server.gui,
                self.controls,
                self._scenario_loaded,
                self.plan_panel.set_status,
                lambda request: self.site_panel.load_scenario_site(request),
            )

    def _build_site_panel(self) -> None:
        """The Site folder (a DEM and obstacles), its scene, and its say in the requests."""
        self.site_panel = SitePanel(
            self.server,
            self.client,
            self.controls,
            DemView(self.server, self.labels),
            self.plan_panel.notify,
            self._site_changed,
            self.results.profile_folder,
        )
        self.controls.site_fields = self.site_panel.request_fields

    def _site_changed(self, field: str) -> None:
        """The Site folder loaded, moved or toggled its DEM or obstacles: the plane gives way
        to the DEM (or comes back), and the change plans as an operator's edit."""
        self.site.plane_shown = not self.site_panel.active
        self.on_control_change(field)

    def _show_on_site(self, plan: schemas.Plan, target: FloatArray) -> None:
        """The plan's clearance floor and obstacle clearances over the DEM, if one is shown."""
        path = Trajectory.from_plan(plan).position_m + target if len(plan.trajectory) > 1 else None
        self.site_panel.show_plan(plan, path, self.controls.values().min_clearance_m)

    def _follow_target(self, target: FloatArray) -> None:
        self.plans.move_to(self.history, target)
        self.vehicle.move_to(target)
        self.risk.move_to(target)
        self.safety.move_to(target)
        self.flown.move_to(target)

    def _pose(self, t_s: float) -> None:
        self.vehicle.pose(t_s)

    def _follow_time(self, t_s: float) -> None:
        """The plots' now line follows the animation (the player throttles it)."""
        self.results.show_time(t_s)

    @property
    def requests_sent(self) -> int:
        """How many plan and replan calls went to the service (for the flood check)."""
        return self.planning.requests_sent

    def close(self) -> None:
        self.sortie.close()
        self.solvers.close()
        self.player.close()
        self.planning.close()
        self.envelope.close()


def _shut_down(
    previous: dict[signal.Signals, Any],
    app: ViewerApp | None,
    server: viser.ViserServer | None,
    client: FiredropClient,
) -> None:
    """Close what ``run`` opened; a second Ctrl-C meanwhile is the same request (the viewer
    is already stopping), so it is not a traceback either."""
    for sig in previous:
        signal.signal(sig, signal.SIG_IGN)
    try:
        if app is not None:
            app.close()
        if server is not None:
            server.stop()
        client.close()
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def run(
    server_url: str,
    host: str = "127.0.0.1",
    port: int = 8080,
    replan_quiet_s: float = REPLAN_QUIET_S,
    banner: bool = True,
) -> int:
    """Serve the viewer until Ctrl-C (or SIGTERM); return 0.

    ``banner``: print the viewer's URL once it listens (``firedrop demo`` prints its own).

    ``FIREDROP_API_KEY``, when set, is sent to the service with every call.
    ``replan_quiet_s``: how long the controls must rest before a background
    re-plan (longer on a slow link, where a drag's updates arrive far apart).
    """
    logging.basicConfig(level=logging.INFO, format="%(name)s: %(message)s")
    # One line per service call would drown the viewer's own messages.
    logging.getLogger("httpx").setLevel(logging.WARNING)
    # Nor do its websocket server's "listening on" and "closing" lines say anything ours do not.
    logging.getLogger("websockets.server").setLevel(logging.WARNING)

    def _stop(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    # A shell starts background jobs with SIGINT ignored; Ctrl-C (and the SIGINT that
    # `firedrop demo` sends) must stop the viewer all the same. Installed before the page
    # answers: a Ctrl-C while the app is still being built must stop it too, not leave
    # Viser's threads running behind a traceback.
    previous = {sig: signal.signal(sig, _stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    server: viser.ViserServer | None = None
    app: ViewerApp | None = None
    client = FiredropClient(server_url, api_key=os.environ.get("FIREDROP_API_KEY"), timeout=60.0)
    try:
        # Viser prints its own URL box whatever ``verbose`` says; ours below is the one line.
        with contextlib.redirect_stdout(io.StringIO()):
            server = viser.ViserServer(host=host, port=port, label="firedrop", verbose=False)
        app = ViewerApp(server, client, replan_quiet_s)
        # Viser moves to the next free port when the asked one is taken: say which.
        if banner:
            print(
                f"firedrop viewer: http://{host}:{server.get_port()} (planning service "
                f"{server_url})",
                flush=True,
            )
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        pass
    finally:
        _shut_down(previous, app, server, client)
    return 0
