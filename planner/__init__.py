"""firedrop's planner: the paper's multi-stage drop OCP, solved, searched and verified.

No web code here. Requests are validated by ``schemas`` (the contract, the
only validator) and arrive as its models (``schemas.PlanRequest``,
``schemas.ReplanRequest``) or as the planner's own :class:`Scenario` and
:class:`ReplanInputs`; a plain mapping is validated on the way in. Plans go
out as :class:`PlanResult`, whose :meth:`~PlanResult.to_dict` is a valid
``schemas.Plan`` for the process and HTTP edges. Importable and testable alone.

The rooms, bottom up: ``model`` (the vehicle and its world), ``ocp`` (the
problem, its typed parameters, its transcription), ``compiled`` (solvers, the
problem cache, code generation, the clock), ``report`` (manoeuvre, trajectory,
verification, the plan), ``sim`` (the vehicle as flown), ``risk`` (the Monte
Carlo), ``search`` (the heading search), ``library`` (solved dives as starts),
``replan`` and ``safety`` (re-plans and the alternative plans), and the facade
:mod:`planner.planner` on top; ``terrain`` (real sites) stands on ``model``. A DEM is
read here (``read_dem``, ``describe_dem``) and handed to ``Planner.plan`` by its id.
"""

from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import schemas
from planner.airspace.request import with_airspace
from planner.compiled.problems import MIN_MAX_SHAPES
from planner.library.dives import setting_problem as library_setting_problem
from planner.model.envelope import Envelope, EnvelopeFigures, envelope_figures, vehicle_envelope
from planner.model.errors import ScenarioError
from planner.model.feasibility import check_scenario
from planner.model.scenario import ReplanInputs, Scenario, VehicleState, validated, vehicle_of
from planner.model.vehicle import Vehicle
from planner.planner import Planner
from planner.report.result import PlanResult
from planner.terrain.dem import MAX_BYTES as MAX_DEM_BYTES
from planner.terrain.dem import MAX_PIXELS as MAX_DEM_PIXELS
from planner.terrain.dem import VERTICAL_DATUMS, Dem, VerticalDatum, describe_dem, read_dem
from planner.terrain.errors import DemError, SiteError
from planner.terrain.request import scenario_in_enu


def check_request(request: Mapping[str, Any] | schemas.PlanRequest) -> None:
    """Validate (a mapping) and physics-check a request without solving; raises
    :class:`ScenarioError`."""
    if isinstance(request, schemas.PlanRequest):
        scenario = Scenario.from_request(request)
    else:
        scenario = Scenario.from_dict(request)
    # The obstacles over the plane: a DEM changes their heights, not their refusals.
    check_scenario(with_airspace(_in_enu_if_known(scenario)))


def _in_enu_if_known(scenario: Scenario) -> Scenario:
    """A WGS84 start in ENU fields where no DEM is needed for it (a target height left to the
    DEM is known to the plan only: it checks that start then)."""
    target = scenario.target
    if target is not None and target.alt_m is None:
        return replace(
            scenario, start=replace(scenario.start, position=None, bearing_from_target_deg=None)
        )
    try:
        return scenario_in_enu(scenario)
    except SiteError as exc:
        raise ScenarioError(exc.loc, exc.message, exc.value, exc.limit) from None


def envelope_dict(
    vehicle: Mapping[str, Any] | schemas.Vehicle, payload_mass_kg: float
) -> dict[str, Any]:
    """Envelope figures (eqs. 3-5) as a dict valid for ``schemas.EnvelopeResponse``."""
    asked = validated(
        schemas.EnvelopeRequest, {"vehicle": vehicle, "payload_mass_kg": payload_mass_kg}
    )
    return vehicle_envelope(vehicle_of(asked.vehicle), asked.payload_mass_kg).to_dict()


__all__ = [
    "MAX_DEM_BYTES",
    "MAX_DEM_PIXELS",
    "MIN_MAX_SHAPES",
    "VERTICAL_DATUMS",
    "Dem",
    "DemError",
    "VerticalDatum",
    "describe_dem",
    "read_dem",
    "Envelope",
    "EnvelopeFigures",
    "PlanResult",
    "Planner",
    "ReplanInputs",
    "Scenario",
    "ScenarioError",
    "Vehicle",
    "VehicleState",
    "check_request",
    "check_scenario",
    "envelope_dict",
    "envelope_figures",
    "library_setting_problem",
    "vehicle_envelope",
]
