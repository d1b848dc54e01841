"""The operator's controls: GUI folders, their values, and the PlanRequest they make.

:class:`ControlValues` is a plain snapshot of every input; :func:`plan_request`
maps it to a :class:`schemas.PlanRequest` and is unit-tested. :class:`ControlPanel`
builds the viser GUI and reads it into a snapshot.

The target lives in a site frame (ENU, origin on the terrain). Plans are
relative to the target, so moving it on the slope changes the request only when
the site is geodetic (the request then carries the target's WGS84 position).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Collection
from dataclasses import dataclass
from typing import Any, Literal

import pymap3d
import viser

import schemas
from viewer.geometry.risk import SAMPLE_FLIGHTS
from viewer.geometry.terrain import gradient, height
from viewer.panels.handles import set_value
from viewer.session.limits import DEFAULT_MAX_DEADLINE_S, control_bounds, deadline_bounds
from viewer.text.glossary import hint

HIGHLIGHT_MARK = "⚠ "
"""Before the label of a control a refusal names (or that changed before it)."""

HeadingRule = Literal["free", "fixed", "sector"]
ReleaseModel = Literal["immediate", "pump", "bucket"]

HEADING_RULES: tuple[HeadingRule, ...] = ("free", "fixed", "sector")
RELEASE_MODELS: tuple[ReleaseModel, ...] = ("immediate", "pump", "bucket")

# The defaults of schemas, read with model_validate({}): the same models as a bare
# constructor, but a type checker without pydantic's plugin sees no missing argument.
PAPER_VEHICLE = schemas.Vehicle.model_validate({})
"""The paper's experiment (schemas' defaults): 3.02 kg hexacopter, 51 N, k = 0.17 kg/m."""
VEHICLE_PRESETS: dict[str, schemas.Vehicle] = {
    "Paper experiment (hexacopter 3.02 kg)": PAPER_VEHICLE,
}
CUSTOM_PRESET = "Custom"

_PUMP = schemas.PumpRelease.model_validate({})
_BUCKET = schemas.BucketRelease.model_validate({})
_START = schemas.Start.model_validate({})
_CONSTRAINTS = schemas.Constraints.model_validate({})
_NODES = schemas.Nodes.model_validate({})
_SAFETY = schemas.Safety.model_validate({})
_FIRE_ZONE = schemas.FireZone.model_validate({})
DEFAULT_CONTACT_BOUND = 1e-3
"""The risk bound the control offers when ticked: the risk box's default warning threshold
(:data:`viewer.text.risk.CONTACT_THRESHOLD`), so the bound asked for and the level warned
about agree."""
DEFAULT_FIRE_RADIUS_M = 5.0
"""The radius the control offers when the operator sets one (the default zone of an
immediate release: half of no footprint plus the 5 m margin)."""


@dataclass(frozen=True)
class ControlValues:
    """Every operator input, as plain numbers and names. Defaults: the paper's experiment."""

    plan_name: str = ""
    """The request's ``name`` (none when empty)."""
    # The target, in the site frame, and the site's WGS84 origin.
    target_east_m: float = 0.0
    target_north_m: float = 0.0
    geodetic: bool = False
    site_lat_deg: float = 50.0767
    site_lon_deg: float = 14.4180
    site_alt_m: float = 250.0
    # Environment.
    wind_speed_mps: float = 0.0
    wind_from_deg: float = 0.0
    grade_percent: float = 0.0
    uphill_deg: float = 0.0
    # Payload and release model (eqs. 8, 9, 11).
    payload_kg: float = 0.85
    release_model: ReleaseModel = "immediate"
    pump_flow_kg_per_s: float = _PUMP.flow_kg_per_s
    hole_area_m2: float = _BUCKET.hole_area_m2
    base_area_m2: float = _BUCKET.base_area_m2
    fluid_density_kg_per_m3: float = _BUCKET.fluid_density_kg_per_m3
    aim: Literal["first", "centroid"] = "first"
    # Vehicle.
    vehicle_mass_kg: float = PAPER_VEHICLE.mass_kg
    max_thrust_n: float = PAPER_VEHICLE.max_thrust_n
    usable_thrust_fraction: float = PAPER_VEHICLE.usable_thrust_fraction
    drag_k_kg_per_m: float = PAPER_VEHICLE.drag_k_kg_per_m
    pitch_gain_per_s: float = PAPER_VEHICLE.pitch_gain_per_s
    # Start and constraints.
    start_distance_m: float = _START.distance_m
    start_altitude_m: float = _START.altitude_m
    start_speed_mps: float = _START.speed_mps
    heading_rule: HeadingRule = "free"
    heading_deg: float = 0.0
    sector_min_deg: float = 0.0
    sector_max_deg: float = 90.0
    min_clearance_m: float = _CONSTRAINTS.min_clearance_m
    # Solver.
    nodes_approach: int = _NODES.approach
    nodes_release: int = _NODES.release
    nodes_recovery: int = _NODES.recovery
    deadline_s: float = 10.0
    # Safety: the stuck-payload branch, the risk bound, the fire zone.
    failsafe: bool = False
    risk_bounded: bool = False
    max_ground_contact_probability: float = DEFAULT_CONTACT_BOUND
    risk_confidence: float = _SAFETY.confidence
    fire_radius_auto: bool = True
    """The service's default radius (from the footprint) instead of ``fire_radius_m``."""
    fire_radius_m: float = DEFAULT_FIRE_RADIUS_M
    plume_height_m: float = _FIRE_ZONE.plume_height_m
    keep_out: bool = _FIRE_ZONE.keep_out


def release(values: ControlValues) -> dict[str, Any]:
    """The release model and its parameters, as the request's fields."""
    if values.release_model == "pump":
        return {"model": "pump", "flow_kg_per_s": values.pump_flow_kg_per_s, "aim": values.aim}
    if values.release_model == "bucket":
        return {
            "model": "bucket",
            "hole_area_m2": values.hole_area_m2,
            "base_area_m2": values.base_area_m2,
            "fluid_density_kg_per_m3": values.fluid_density_kg_per_m3,
            "aim": values.aim,
        }
    return {"model": "immediate"}


def constraints(values: ControlValues) -> dict[str, Any]:
    """Clearance and the heading rule: free, fixed (psi) or a clockwise sector."""
    heading: float | None = None
    sector: dict[str, float] | None = None
    if values.heading_rule == "fixed":
        heading = values.heading_deg % 360.0
    elif values.heading_rule == "sector":
        sector = {
            "min_deg": values.sector_min_deg % 360.0,
            "max_deg": values.sector_max_deg % 360.0,
        }
    return {
        "min_clearance_m": values.min_clearance_m,
        "heading_deg": heading,
        "heading_sector_deg": sector,
    }


def safety(values: ControlValues) -> dict[str, Any]:
    """The stuck-payload failsafe and the ground-contact bound (none unless ticked)."""
    return {
        "failsafe": "stuck_payload" if values.failsafe else "none",
        "max_ground_contact_probability": (
            values.max_ground_contact_probability if values.risk_bounded else None
        ),
        "confidence": values.risk_confidence,
    }


def fire_zone(values: ControlValues) -> dict[str, Any]:
    """The fire zone: the service's default radius unless the operator sets one."""
    return {
        "radius_m": None if values.fire_radius_auto else values.fire_radius_m,
        "plume_height_m": values.plume_height_m,
        "keep_out": values.keep_out,
    }


def target_geodetic(values: ControlValues) -> schemas.GeodeticPoint | None:
    """The target on WGS84 when the site is geodetic: the site origin plus the target's ENU."""
    if not values.geodetic:
        return None
    if values.target_east_m == 0.0 and values.target_north_m == 0.0:
        # The site origin itself: exact, so a loaded scenario's target comes back unchanged.
        return schemas.GeodeticPoint(
            lat_deg=values.site_lat_deg, lon_deg=values.site_lon_deg, alt_m=values.site_alt_m
        )
    r = gradient(values.grade_percent, values.uphill_deg)
    up_m = float(height(r, (values.target_east_m, values.target_north_m)))
    lat, lon, alt = pymap3d.enu2geodetic(
        values.target_east_m,
        values.target_north_m,
        up_m,
        values.site_lat_deg,
        values.site_lon_deg,
        values.site_alt_m,
    )
    return schemas.GeodeticPoint(lat_deg=float(lat), lon_deg=float(lon), alt_m=float(alt))


def site_offset(values: ControlValues, lat_deg: float, lon_deg: float) -> tuple[float, float]:
    """East and north (m) of a typed WGS84 position from the site origin."""
    east, north, _ = pymap3d.geodetic2enu(
        lat_deg,
        lon_deg,
        values.site_alt_m,
        values.site_lat_deg,
        values.site_lon_deg,
        values.site_alt_m,
    )
    return float(east), float(north)


CONTROL_HINTS: dict[str, str] = {
    "wind_from_deg": "The compass bearing the wind blows FROM (meteorological), degrees",
    "uphill_deg": "The compass bearing of the steepest ascent, degrees",
    "grade_percent": "The terrain's slope: 100 % is 45 degrees",
    "vehicle_mass_kg": hint("m_UAV"),
    "max_thrust_n": "All motors together at full throttle, N",
    "usable_thrust_fraction": "The share of the maximum thrust the plan may use (the paper: 0.8)",
    "drag_k_kg_per_m": hint("k"),
    "pitch_gain_per_s": hint("K_theta"),
    "min_clearance_m": hint("h_min"),
    "start_distance_m": "d: how far before the target the manoeuvre starts, m",
    "start_altitude_m": "h: how high above the target's ground it starts, m",
    "max_ground_contact_probability": hint("P(ground contact)"),
    "risk_bounded": "Plan until the closed-loop P(ground contact) is at most the bound",
    "failsafe": hint("failsafe"),
    "site_alt_m": "The target's ground height: WGS84 ellipsoidal (the request's alt_datum)",
}
"""The hover texts of the controls whose label is a symbol or needs its datum."""


DEFAULT_CARRIED: dict[str, Any] = {"risk": {"sample_flights": SAMPLE_FLIGHTS}}
"""Request sections no control sets, as the viewer sends them unless a loaded scenario
says otherwise: the risk box and the scene draw a few sampled flights (viewer.views.risk)."""


def request_fields(values: ControlValues, carried: dict[str, Any] | None = None) -> dict[str, Any]:
    """The request the Plan button sends, as plain JSON fields (not yet validated).

    ``carried`` holds the sections no control sets (weights, uncertainty, risk,
    conventional), as a loaded scenario had them; the default is :data:`DEFAULT_CARRIED`.
    """
    target = target_geodetic(values)
    fields = {
        "name": values.plan_name.strip() or None,
        "vehicle": {
            "mass_kg": values.vehicle_mass_kg,
            "max_thrust_n": values.max_thrust_n,
            "usable_thrust_fraction": values.usable_thrust_fraction,
            "drag_k_kg_per_m": values.drag_k_kg_per_m,
            "pitch_gain_per_s": values.pitch_gain_per_s,
        },
        "payload": {"mass_kg": values.payload_kg, "release": release(values)},
        "environment": {
            "wind": {
                "speed_mps": values.wind_speed_mps,
                "from_bearing_deg": values.wind_from_deg % 360.0,
            },
            "terrain": {
                "grade_percent": values.grade_percent,
                "uphill_bearing_deg": values.uphill_deg % 360.0,
            },
        },
        "start": {
            "distance_m": values.start_distance_m,
            "altitude_m": values.start_altitude_m,
            "speed_mps": values.start_speed_mps,
        },
        "constraints": constraints(values),
        "nodes": {
            "approach": values.nodes_approach,
            "release": values.nodes_release,
            "recovery": values.nodes_recovery,
        },
        "target": None if target is None else target.model_dump(),
        "safety": safety(values),
        "fire_zone": fire_zone(values),
    }
    fields.update(DEFAULT_CARRIED if carried is None else carried)
    return fields


def plan_request(
    values: ControlValues, carried: dict[str, Any] | None = None
) -> schemas.PlanRequest:
    """The request the Plan button sends, validated by the schema as the service would
    (pydantic's ValidationError on bad input, located in the request's own paths)."""
    return schemas.PlanRequest.model_validate(request_fields(values, carried))


def vehicle_values(vehicle: schemas.Vehicle) -> dict[str, float]:
    """The ControlValues fields of a vehicle preset."""
    return {
        "vehicle_mass_kg": vehicle.mass_kg,
        "max_thrust_n": vehicle.max_thrust_n,
        "usable_thrust_fraction": vehicle.usable_thrust_fraction,
        "drag_k_kg_per_m": vehicle.drag_k_kg_per_m,
        "pitch_gain_per_s": vehicle.pitch_gain_per_s,
    }


class ControlPanel:
    """The operator's GUI folders. Call :meth:`values` for a snapshot.

    ``on_change(field_name)`` is called after the operator changes any input
    (not after the app sets one), so the app can redraw and re-plan.
    """

    def __init__(
        self,
        gui: viser.GuiApi,
        initial: ControlValues | None = None,
        max_deadline_s: float = DEFAULT_MAX_DEADLINE_S,
    ) -> None:
        self._gui = gui
        self._handles: dict[str, viser.GuiInputHandle] = {}
        self._labels: dict[str, tuple[str, str | None]] = {}
        self.highlighted: frozenset[str] = frozenset()
        """The controls marked by the last refusal."""
        self._listeners: list[Callable[[str], None]] = []
        self._setting = False
        self._max_deadline_s = max_deadline_s
        self.carried: dict[str, Any] = dict(DEFAULT_CARRIED)
        """The request's sections no control sets (a loaded scenario's, or the default)."""
        self.site_fields: Callable[[dict[str, Any]], dict[str, Any]] | None = None
        """The Site folder's hook: a request's fields over its DEM and obstacles."""
        v = initial or ControlValues()

        self.scenario_folder = gui.add_folder("Scenario", expand_by_default=False)
        with self.scenario_folder:
            name = gui.add_text("Plan name", v.plan_name, hint="Sent as the request's name")
            self._register("plan_name", name)
        self._build_target(v)
        with gui.add_folder("Environment"):
            self._slider("wind_speed_mps", "Wind speed (m/s)", v.wind_speed_mps, 0.5)
            self._slider("wind_from_deg", "Wind from (deg)", v.wind_from_deg, 5)
            self._slider("grade_percent", "Terrain grade (%)", v.grade_percent, 5)
            self._slider("uphill_deg", "Uphill bearing (deg)", v.uphill_deg, 5)
        self._build_payload(v)
        self._build_vehicle(v)
        self._build_start(v)
        self._build_safety(v)
        with gui.add_folder("Solver", expand_by_default=False):
            self._number("nodes_approach", "Nodes approach", v.nodes_approach, 1)
            self._number("nodes_release", "Nodes release", v.nodes_release, 1)
            self._number("nodes_recovery", "Nodes recovery", v.nodes_recovery, 1)
            deadline = deadline_bounds(max_deadline_s)
            self._register(
                "deadline_s",
                gui.add_number(
                    "Deadline (s)", v.deadline_s, min=deadline.lower, max=deadline.upper, step=0.5
                ),
            )

        self._wire_dependent_inputs()
        self._refresh_visibility()
        self._refresh_target_geodetic()

    def _build_target(self, v: ControlValues) -> None:
        gui = self._gui
        with gui.add_folder("Target"):
            self.pick_button = gui.add_button(
                "Pick target on terrain", hint="Then click the terrain in the 3D view"
            )
            # The target's place on the site is the viewer's own: no schema bound.
            self._number("target_east_m", "East (m)", v.target_east_m, 0.5, (-5000, 5000))
            self._number("target_north_m", "North (m)", v.target_north_m, 0.5, (-5000, 5000))
            self._checkbox("geodetic", "Geodetic site (WGS84)", v.geodetic)
            self._number("site_lat_deg", "Site lat (deg)", v.site_lat_deg, 1e-6)
            self._number("site_lon_deg", "Site lon (deg)", v.site_lon_deg, 1e-6)
            self._number("site_alt_m", "Site alt, ellipsoid (m)", v.site_alt_m, 0.1)
            self.target_lat = gui.add_number("Target lat (deg)", 0.0, step=1e-6)
            self.target_lon = gui.add_number("Target lon (deg)", 0.0, step=1e-6)

    def _build_payload(self, v: ControlValues) -> None:
        gui = self._gui
        self.payload_folder = gui.add_folder("Payload")
        with self.payload_folder:
            self._number("payload_kg", "Payload (kg)", v.payload_kg, 0.01)
            self._dropdown("release_model", "Release model", RELEASE_MODELS, v.release_model)
            self._number("pump_flow_kg_per_s", "Pump flow (kg/s)", v.pump_flow_kg_per_s, 0.1)
            self._number("hole_area_m2", "Hole area (m²)", v.hole_area_m2, 1e-4)
            self._number("base_area_m2", "Bucket base (m²)", v.base_area_m2, 1e-3)
            self._number(
                "fluid_density_kg_per_m3", "Fluid density (kg/m³)", v.fluid_density_kg_per_m3, 10
            )
            self._dropdown("aim", "Aim parcel", ("first", "centroid"), v.aim)

    def _build_vehicle(self, v: ControlValues) -> None:
        gui = self._gui
        with gui.add_folder("Vehicle", expand_by_default=False):
            self.preset = gui.add_dropdown(
                "Preset",
                (*VEHICLE_PRESETS, CUSTOM_PRESET),
                initial_value=next(iter(VEHICLE_PRESETS)),
            )
            self._number("vehicle_mass_kg", "Mass m_UAV (kg)", v.vehicle_mass_kg, 0.01)
            self._number("max_thrust_n", "Max thrust (N)", v.max_thrust_n, 0.1)
            self._number(
                "usable_thrust_fraction", "Usable fraction", v.usable_thrust_fraction, 0.01
            )
            self._number("drag_k_kg_per_m", "Drag k (kg/m)", v.drag_k_kg_per_m, 0.01)
            self._number("pitch_gain_per_s", "K_theta (1/s)", v.pitch_gain_per_s, 0.1)

    def _build_start(self, v: ControlValues) -> None:
        gui = self._gui
        with gui.add_folder("Start and heading"):
            # Typed, not slid: the service takes 1-1000 m and 0.5-500 m, too far for a slider.
            self._number("start_distance_m", "Start distance d (m)", v.start_distance_m, 1)
            self._number("start_altitude_m", "Start altitude h (m)", v.start_altitude_m, 1)
            self._slider("start_speed_mps", "Start speed (m/s)", v.start_speed_mps, 0.5)
            self._dropdown("heading_rule", "Heading rule", HEADING_RULES, v.heading_rule)
            self._slider("heading_deg", "Heading (deg)", v.heading_deg, 1)
            self._slider("sector_min_deg", "Sector from (deg)", v.sector_min_deg, 5)
            self._slider("sector_max_deg", "Sector to (deg)", v.sector_max_deg, 5)
            self._number("min_clearance_m", "Min clearance (m)", v.min_clearance_m, 0.5)

    def _build_safety(self, v: ControlValues) -> None:
        """The safety modes: the stuck-payload branch, the risk bound, the fire zone."""
        gui = self._gui
        self.safety_folder = gui.add_folder("Safety", expand_by_default=False)
        with self.safety_folder:
            self._checkbox("failsafe", "Stuck-payload failsafe", v.failsafe)
            self._checkbox("risk_bounded", "Bound ground contact", v.risk_bounded)
            self._number(
                "max_ground_contact_probability",
                "Max P(ground contact)",
                v.max_ground_contact_probability,
                1e-4,
            )
            self._number("risk_confidence", "Bound confidence", v.risk_confidence, 0.01)
            self._checkbox("fire_radius_auto", "Zone radius from footprint", v.fire_radius_auto)
            self._number("fire_radius_m", "Fire zone radius (m)", v.fire_radius_m, 0.5)
            self._number("plume_height_m", "Plume height (m)", v.plume_height_m, 0.5)
            self._checkbox("keep_out", "Keep out of the plume", v.keep_out)

    # Building blocks. Each input reports its own field name on change.

    def _register(self, field: str, handle: viser.GuiInputHandle) -> None:
        self._handles[field] = handle
        self._labels[field] = (handle.label, handle.hint)

        @handle.on_update
        def _(event: viser.GuiEvent) -> None:
            if event.client is None or self._setting:
                return  # Set by the app, not by the operator.
            self.notify_changed(field)

    def _number(
        self,
        field: str,
        label: str,
        value: float,
        step: float,
        bounds: tuple[float, float] | None = None,
    ) -> None:
        """A typed number, bounded as the service bounds it (``bounds`` for viewer-only fields),
        with its symbol's hover text when it has one (:data:`CONTROL_HINTS`)."""
        if bounds is None:
            limit = control_bounds(field)
            low, high = limit.lower, limit.upper
        else:
            low, high = bounds
        handle = self._gui.add_number(
            label, value, min=low, max=high, step=step, hint=CONTROL_HINTS.get(field)
        )
        self._register(field, handle)

    def _slider(self, field: str, label: str, value: float, step: float) -> None:
        """A slider over exactly the service's range of ``field``."""
        limit = control_bounds(field)
        assert limit.lower is not None and limit.upper is not None, f"{field} is unbounded"
        self._register(
            field,
            self._gui.add_slider(
                label,
                min=limit.lower,
                max=limit.upper,
                step=step,
                initial_value=value,
                hint=CONTROL_HINTS.get(field),
            ),
        )

    def _checkbox(self, field: str, label: str, value: bool) -> None:
        self._register(field, self._gui.add_checkbox(label, value, hint=CONTROL_HINTS.get(field)))

    def _dropdown(self, field: str, label: str, options: tuple[str, ...], value: str) -> None:
        self._register(field, self._gui.add_dropdown(label, options, initial_value=value))

    def notify_changed(self, field: str) -> None:
        """What follows an operator's change of ``field``: preset, visibility, listeners."""
        if field in vehicle_values(PAPER_VEHICLE):
            set_value(self.preset, CUSTOM_PRESET)
        if field in (
            "release_model",
            "heading_rule",
            "geodetic",
            "risk_bounded",
            "fire_radius_auto",
        ):
            self._refresh_visibility()
        if field in (
            "target_east_m",
            "target_north_m",
            "geodetic",
            "site_lat_deg",
            "site_lon_deg",
            "site_alt_m",
            "grade_percent",
            "uphill_deg",
        ):
            self._refresh_target_geodetic()
        for listener in self._listeners:
            listener(field)

    def _wire_dependent_inputs(self) -> None:
        @self.preset.on_update
        def _(event: viser.GuiEvent) -> None:
            vehicle = VEHICLE_PRESETS.get(self.preset.value)
            if event.client is None or vehicle is None:
                return
            self.set(**vehicle_values(vehicle))
            for listener in self._listeners:
                listener("vehicle_mass_kg")

        # Typing the target's lat/lon moves it in the site frame.
        for handle in (self.target_lat, self.target_lon):

            @handle.on_update
            def _(event: viser.GuiEvent) -> None:
                if event.client is None or self._setting:
                    return
                east, north = site_offset(
                    self.values(), self.target_lat.value, self.target_lon.value
                )
                self.set(target_east_m=east, target_north_m=north)
                for listener in self._listeners:
                    listener("target_east_m")

    def _refresh_visibility(self) -> None:
        model = self._handles["release_model"].value
        self._handles["pump_flow_kg_per_s"].visible = model == "pump"
        for field in ("hole_area_m2", "base_area_m2", "fluid_density_kg_per_m3"):
            self._handles[field].visible = model == "bucket"
        self._handles["aim"].visible = model != "immediate"
        self._handles["nodes_release"].visible = model != "immediate"
        rule = self._handles["heading_rule"].value
        self._handles["heading_deg"].visible = rule == "fixed"
        self._handles["sector_min_deg"].visible = rule == "sector"
        self._handles["sector_max_deg"].visible = rule == "sector"
        geodetic = bool(self._handles["geodetic"].value)
        for field in ("site_lat_deg", "site_lon_deg", "site_alt_m"):
            self._handles[field].visible = geodetic
        self.target_lat.visible = geodetic
        self.target_lon.visible = geodetic
        bounded = bool(self._handles["risk_bounded"].value)
        self._handles["max_ground_contact_probability"].visible = bounded
        self._handles["risk_confidence"].visible = bounded
        self._handles["fire_radius_m"].visible = not self._handles["fire_radius_auto"].value

    def _refresh_target_geodetic(self) -> None:
        point = target_geodetic(dataclasses.replace(self.values(), geodetic=True))
        if point is None:
            return  # Not reached: the snapshot above is of a geodetic site.
        self._setting = True
        try:
            set_value(self.target_lat, round(point.lat_deg, 7))
            set_value(self.target_lon, round(point.lon_deg, 7))
        finally:
            self._setting = False

    # Public surface.

    def on_change(self, listener: Callable[[str], None]) -> None:
        """Call ``listener(field)`` after the operator changes an input."""
        self._listeners.append(listener)

    def values(self) -> ControlValues:
        """A snapshot of every input."""
        return ControlValues(**{f: h.value for f, h in self._handles.items()})

    def set(self, **fields: float | str | bool) -> None:
        """Set inputs from the app (no change is reported back)."""
        self._setting = True
        try:
            for name, value in fields.items():
                set_value(self._handles[name], value)
        finally:
            self._setting = False
        if {"target_east_m", "target_north_m"} & fields.keys():
            self._refresh_target_geodetic()

    def request(self) -> schemas.PlanRequest:
        fields = request_fields(self.values(), self.carried)
        if self.site_fields is not None:
            fields = self.site_fields(fields)
        return schemas.PlanRequest.model_validate(fields)

    def highlight(self, fields: Collection[str], why: str) -> None:
        """Mark ``fields`` (their label starts with :data:`HIGHLIGHT_MARK`, their hover text
        is ``why``), and unmark the rest."""
        self.clear_highlight()
        for field in sorted(fields):
            handle = self._handles.get(field)
            if handle is None:
                continue
            label, _ = self._labels[field]
            handle.label = HIGHLIGHT_MARK + label
            handle.hint = why
            self.highlighted |= {field}

    def clear_highlight(self) -> None:
        """Every control back to its own label and hover text."""
        for field in self.highlighted:
            label, own_hint = self._labels[field]
            self._handles[field].label = label
            self._handles[field].hint = own_hint
        self.highlighted = frozenset()

    def load(self, values: ControlValues, carried: dict[str, Any]) -> None:
        """Show a loaded scenario: every input, and the sections no control sets."""
        self.carried = dict(carried)
        self.set(**dataclasses.asdict(values))
        set_value(self.preset, CUSTOM_PRESET)
        self._refresh_visibility()
