"""A scenario file: the plan request as JSON, saved from the controls and loaded back.

A scenario is exactly a ``PlanRequest`` (``POST /v1/plans`` takes the file as
it is). :func:`values_from_request` is the inverse of
:func:`viewer.panels.controls.plan_request`: the controls it gives, with the
sections no control sets carried along, make the same request again.
"""

from __future__ import annotations

import dataclasses
import json
import re
from collections.abc import Callable
from typing import Any

import pydantic
import viser

import schemas
from viewer.panels.controls import ControlPanel, ControlValues
from viewer.text.status import Tone

CARRIED_SECTIONS = ("weights", "uncertainty", "risk", "conventional")
"""Request sections no control sets: a loaded scenario keeps them as they were."""


def scenario_json(request: schemas.PlanRequest) -> bytes:
    """The scenario file of ``request``: its JSON, indented for a person to read."""
    return request.model_dump_json(indent=2).encode()


def scenario_filename(request: schemas.PlanRequest) -> str:
    """``firedrop-<name>.json``, the name made safe for a file system."""
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "-", request.name or "scenario").strip("-.")
    return f"firedrop-{stem or 'scenario'}.json"


def read_scenario(content: bytes) -> schemas.PlanRequest:
    """Parse a scenario file as the service would (pydantic's ValidationError if it is not one).

    A file that is not JSON at all is a ValueError naming what was wrong.
    """
    try:
        fields = json.loads(content)
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(
            f"the file is not JSON ({exc}); save a scenario to see the format"
        ) from exc
    return schemas.PlanRequest.model_validate(fields)


def _heading_values(constraints: schemas.Constraints) -> dict[str, Any]:
    if constraints.heading_deg is not None:
        return {"heading_rule": "fixed", "heading_deg": constraints.heading_deg}
    sector = constraints.heading_sector_deg
    if sector is not None:
        return {
            "heading_rule": "sector",
            "sector_min_deg": sector.min_deg,
            "sector_max_deg": sector.max_deg,
        }
    return {"heading_rule": "free"}


def _release_values(release: schemas.Release) -> dict[str, Any]:
    if isinstance(release, schemas.PumpRelease):
        return {
            "release_model": "pump",
            "pump_flow_kg_per_s": release.flow_kg_per_s,
            "aim": release.aim,
        }
    if isinstance(release, schemas.BucketRelease):
        return {
            "release_model": "bucket",
            "hole_area_m2": release.hole_area_m2,
            "base_area_m2": release.base_area_m2,
            "fluid_density_kg_per_m3": release.fluid_density_kg_per_m3,
            "aim": release.aim,
        }
    return {"release_model": "immediate"}


def _safety_values(request: schemas.PlanRequest, current: ControlValues) -> dict[str, Any]:
    """The Safety folder of a request; an unset bound or radius keeps the control's value
    (unticked), so ticking it again offers what the operator had."""
    safety, zone = request.safety, request.fire_zone
    bound = safety.max_ground_contact_probability
    return {
        "failsafe": safety.failsafe == "stuck_payload",
        "risk_bounded": bound is not None,
        "max_ground_contact_probability": (
            current.max_ground_contact_probability if bound is None else bound
        ),
        "risk_confidence": safety.confidence,
        "fire_radius_auto": zone.radius_m is None,
        "fire_radius_m": current.fire_radius_m if zone.radius_m is None else zone.radius_m,
        "plume_height_m": zone.plume_height_m,
        "keep_out": zone.keep_out,
    }


def _site_values(request: schemas.PlanRequest, current: ControlValues) -> dict[str, Any]:
    """A geodetic request puts the site origin at its target; a local one keeps the site.

    Over a DEM the target's height is null (the planner takes the DEM's ground): the site's
    height stays as the Site folder set it, on the DEM."""
    if request.target is None:
        return {"geodetic": False}
    alt_m = request.target.alt_m
    return {
        "geodetic": True,
        "site_lat_deg": request.target.lat_deg,
        "site_lon_deg": request.target.lon_deg,
        "site_alt_m": current.site_alt_m if alt_m is None else alt_m,
        "target_east_m": 0.0,
        "target_north_m": 0.0,
    }


def values_from_request(
    request: schemas.PlanRequest, current: ControlValues
) -> tuple[ControlValues, dict[str, Any]]:
    """The controls that make ``request``, and the sections they carry unchanged.

    What a request does not hold (the deadline, a local target's place on the
    site) stays as in ``current``.
    """
    vehicle, start, environment = request.vehicle, request.start, request.environment
    fields: dict[str, Any] = {
        "plan_name": request.name or "",
        "wind_speed_mps": environment.wind.speed_mps,
        "wind_from_deg": environment.wind.from_bearing_deg,
        "grade_percent": environment.terrain.grade_percent,
        "uphill_deg": environment.terrain.uphill_bearing_deg,
        "payload_kg": request.payload.mass_kg,
        "vehicle_mass_kg": vehicle.mass_kg,
        "max_thrust_n": vehicle.max_thrust_n,
        "usable_thrust_fraction": vehicle.usable_thrust_fraction,
        "drag_k_kg_per_m": vehicle.drag_k_kg_per_m,
        "pitch_gain_per_s": vehicle.pitch_gain_per_s,
        "start_distance_m": start.distance_m,
        "start_altitude_m": start.altitude_m,
        "start_speed_mps": start.speed_mps,
        "min_clearance_m": request.constraints.min_clearance_m,
        "nodes_approach": request.nodes.approach,
        "nodes_release": request.nodes.release,
        "nodes_recovery": request.nodes.recovery,
        **_heading_values(request.constraints),
        **_release_values(request.payload.release),
        **_site_values(request, current),
        **_safety_values(request, current),
    }
    carried = request.model_dump(mode="json", include=set(CARRIED_SECTIONS))
    return dataclasses.replace(current, **fields), carried


class ScenarioPanel:
    """Save the controls' request as a file, and load one back (then it is planned).

    Built inside the Scenario folder; ``on_loaded`` is called after the controls
    show a loaded scenario, ``report`` says what went wrong with a file, ``load_site``
    puts a scenario's DEM and obstacles in place (the Site folder's) or says why not.
    """

    def __init__(
        self,
        gui: viser.GuiApi,
        controls: ControlPanel,
        on_loaded: Callable[[], None],
        report: Callable[[str, Tone], None],
        load_site: Callable[[schemas.PlanRequest], str | None] | None = None,
    ) -> None:
        self._controls = controls
        self._on_loaded = on_loaded
        self._report = report
        self._load_site = load_site
        self.save_button = gui.add_button(
            "Save scenario",
            icon=viser.Icon.DEVICE_FLOPPY,
            hint="Download the request as a JSON file",
        )
        self.load_button = gui.add_upload_button(
            "Load scenario",
            icon=viser.Icon.UPLOAD,
            mime_type="application/json",
            hint="A saved scenario, or any PlanRequest JSON; it is planned at once",
        )
        self.save_button.on_click(self._save)
        self.load_button.on_upload(self._load)

    def _save(self, event: viser.GuiEvent) -> None:
        try:
            request = self._controls.request()
        except pydantic.ValidationError as exc:
            self._report(
                f"Cannot save: the inputs are not a valid request ({exc.error_count()} "
                "errors); press Plan to see them.",
                "error",
            )
            return
        if event.client is not None:
            event.client.send_file_download(
                scenario_filename(request), scenario_json(request), save_immediately=True
            )

    def _load(self, event: viser.GuiEvent) -> None:
        upload = self.load_button.value
        self.load_file(upload.content, upload.name)

    def load_file(self, content: bytes, name: str) -> None:
        """Load a scenario file into the controls and plan it (an upload, or a test)."""
        try:
            request = read_scenario(content)
        except (ValueError, pydantic.ValidationError) as exc:
            self._report(f"{name} is not a scenario: {exc}", "error")
            return
        # The site first (its DEM, target, obstacles): a scenario whose site cannot be put in
        # place is not loaded, and putting it in place moves controls the file then sets.
        why = self._load_site(request) if self._load_site is not None else None
        if why is not None:
            self._report(f"{name} not loaded: {why}.", "error")
            return
        values, carried = values_from_request(request, self._controls.values())
        self._controls.load(values, carried)
        self._report(f"Loaded {name}.", "info")
        self._on_loaded()
