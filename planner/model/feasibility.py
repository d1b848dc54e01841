"""Physics checks on a scenario before any solver runs.

Each failure is a :class:`ScenarioError` naming the field to change, the
value and the limit, in the operator's terms: a vehicle that cannot hover
with its payload, a crosswind whose drag eats the usable thrust (eq. 7), a
start below the clearance or under the terrain.
"""

from __future__ import annotations

import math

import schemas
from planner.model.constants import GRAVITY_MPS2, MAX_STEP_S
from planner.model.environment import conditions, crosswind_drag
from planner.model.errors import ScenarioError
from planner.model.scenario import Scenario


def check_scenario(scenario: Scenario) -> None:
    """Raise :class:`ScenarioError` if no heading allowed can be flown at all."""
    _check_site_fields(scenario)
    vehicle = scenario.vehicle
    thrust = vehicle.usable_thrust_n
    weight = scenario.loaded_mass_kg * GRAVITY_MPS2
    if thrust <= weight:
        lightest = thrust / GRAVITY_MPS2 - vehicle.mass_kg
        hint = (
            f"use a payload below {lightest:.2f} kg"
            if lightest > 0
            else "raise vehicle.max_thrust_n or usable_thrust_fraction"
        )
        raise ScenarioError(
            "payload.mass_kg",
            f"cannot hover: T/W = {thrust / weight:.2f} with the payload (usable thrust "
            f"{thrust:.1f} N against a weight of {weight:.1f} N); it must exceed 1, so {hint}",
            scenario.payload.mass_kg,
            max(lightest, 0.0),
        )
    clearance = scenario.constraints.min_clearance_m
    if scenario.start.altitude_m <= clearance:
        raise ScenarioError(
            "start.altitude_m",
            f"the start ({scenario.start.altitude_m:g} m above the target) must be higher "
            f"than the minimum clearance ({clearance:g} m)",
            scenario.start.altitude_m,
            clearance,
        )
    _check_time_budget(scenario)
    headings = allowed_headings(scenario)
    reasons = [heading_problem(scenario, h) for h in headings]
    flyable = [h for h, r in zip(headings, reasons, strict=True) if r is None]
    if flyable:
        return
    fixed = scenario.constraints.heading_deg is not None
    loc, message, value, limit = next(r for r in reasons if r is not None)
    if not fixed:
        message = "no allowed heading can be flown: " + message
    raise ScenarioError(loc, message, value, limit)


def _check_site_fields(scenario: Scenario) -> None:
    """A DEM is placed about the target, and a target height left to a DEM needs one."""
    env, target = scenario.environment, scenario.target
    if env.terrain.dem_id is not None and target is None:
        # Before any job is accepted: a DEM is placed about the target's WGS84 position.
        raise ScenarioError(
            "target",
            "a DEM needs the target's WGS84 position (target.lat_deg, target.lon_deg) to put "
            "the plan on it: give the request's target",
            None,
            None,
        )
    if target is not None and target.alt_m is None and env.terrain.dem_id is None:
        raise ScenarioError(
            "target.alt_m",
            "is null, which takes the target's height from a DEM, and the request names none: "
            "give the height of the target's ground, or the DEM that has it "
            "(environment.terrain.dem_id)",
            None,
            None,
        )


def _check_time_budget(scenario: Scenario) -> None:
    """Stages last at most N x MAX_STEP_S: the run-in and the release must fit."""
    nodes = scenario.nodes
    v = scenario.vehicle
    best_speed = (
        math.sqrt(v.usable_thrust_n / v.drag_k_kg_per_m) + scenario.environment.wind.speed_mps
    )
    longest = nodes.approach * MAX_STEP_S
    if scenario.start.distance_m > best_speed * longest:
        raise ScenarioError(
            "start.distance_m",
            f"{scenario.start.distance_m:g} m cannot be flown in the at most {longest:g} s that "
            f"{nodes.approach} approach intervals of at most {MAX_STEP_S:g} s allow, even at "
            f"{best_speed:.1f} m/s (v_max plus the wind); start closer or use more approach nodes",
            scenario.start.distance_m,
            best_speed * longest,
        )
    # The release model knows how long its release takes (the pump's, the bucket's).
    scenario.payload.release.check_duration(
        scenario.payload.mass_kg, v, nodes.release, nodes.release * MAX_STEP_S
    )


def allowed_headings(scenario: Scenario, step_deg: float = 5.0) -> list[float]:
    """Headings the request allows, on a grid of ``step_deg`` (the fixed one if fixed)."""
    c = scenario.constraints
    if c.heading_deg is not None:
        return [c.heading_deg % 360.0]
    if c.heading_sector_deg is None:
        return [i * step_deg for i in range(int(round(360.0 / step_deg)))]
    lo, hi = c.heading_sector_deg
    width = (hi - lo) % 360.0
    if width == 0.0:
        return [lo % 360.0]
    count = max(int(math.ceil(width / step_deg)), 1)
    return [(lo + width * i / count) % 360.0 for i in range(count + 1)]


def heading_problem(scenario: Scenario, heading_deg: float):
    """Why ``heading_deg`` cannot be flown, as (loc, message, value, limit), or None."""
    ground = _ground_problem(scenario, heading_deg)
    if ground is not None or scenario.airspace is None:
        return ground
    start = scenario.start
    return scenario.airspace.heading_problem(heading_deg, start.distance_m, start.altitude_m)


def _ground_problem(scenario: Scenario, heading_deg: float):
    """Why ``heading_deg`` cannot be flown in this wind over this ground, or None."""
    vehicle = scenario.vehicle
    thrust = vehicle.usable_thrust_n
    k = vehicle.drag_k_kg_per_m
    plane = conditions(scenario.environment, heading_deg)
    across = crosswind_drag(k, plane.wind_across)
    if across >= 0.95 * thrust:
        wind = scenario.environment.wind.speed_mps
        return (
            "environment.wind.speed_mps",
            f"at heading {heading_deg:.0f} deg the crosswind of {abs(plane.wind_across):.1f} m/s "
            f"drags with {across:.1f} N, above 95 % of the usable thrust ({thrust:.1f} N) "
            "(eq. 7); choose another heading or wait for less wind",
            wind,
            math.sqrt(0.95 * thrust / k),
        )
    # Holding the start point: thrust must balance weight, drag and crosswind.
    start = scenario.start
    in_plane_limit = math.sqrt(thrust**2 - across**2)
    airspeed = start.speed_mps - plane.wind_along
    drag_x = k * airspeed * abs(airspeed)
    drag_z = k * plane.wind_vertical * abs(plane.wind_vertical)
    needed = math.hypot(drag_x, scenario.loaded_mass_kg * GRAVITY_MPS2 - drag_z)
    if needed > in_plane_limit:
        return (
            "environment.wind.speed_mps",
            f"at heading {heading_deg:.0f} deg the vehicle cannot hold the start point in this "
            f"wind: it needs {needed:.1f} N of thrust in the plane, {in_plane_limit:.1f} N are "
            "left; reduce the wind, the payload or start.speed_mps",
            scenario.environment.wind.speed_mps,
            None,
        )
    # The start lies distance_m behind the target: the terrain there is at -d * rise.
    start_clearance = start.altitude_m + start.distance_m * plane.rise
    h_min = scenario.constraints.min_clearance_m
    if scenario.site is not None:
        return _start_over_dem(scenario, heading_deg, h_min)
    if start_clearance < h_min:
        return (
            "start.altitude_m",
            f"at heading {heading_deg:.0f} deg the start point is {start_clearance:.1f} m above "
            f"the terrain under it (the slope rises {-plane.rise * 100:.0f} % towards the start), "
            f"below the clearance of {h_min:g} m; start higher or closer",
            start.altitude_m,
            start.altitude_m + h_min - start_clearance,
        )
    return None


def _start_over_dem(scenario: Scenario, heading_deg: float, h_min: float):
    """Why the start cannot be flown over the scenario's DEM at ``heading_deg`` (off the
    raster, or below the clearance over its ground), or None."""
    start = scenario.start
    ground = scenario.site.ground_behind_m(heading_deg, start.distance_m)
    if not math.isfinite(ground):
        return (
            "environment.terrain.dem_id",
            f"at heading {heading_deg:.0f} deg the start, {start.distance_m:g} m before the "
            "target, is off the DEM or in a void: give a DEM that covers it, or start closer",
            None,
            None,
        )
    start_clearance = start.altitude_m - ground
    if start_clearance < h_min:
        return (
            "start.altitude_m",
            f"at heading {heading_deg:.0f} deg the start point is {start_clearance:.1f} m above "
            f"the DEM's ground under it ({ground:.1f} m above the target's), below the "
            f"clearance of {h_min:g} m; start higher or closer",
            start.altitude_m,
            ground + h_min,
        )
    return None


STOPPED_AT_DEADLINE = "User_Requested_Stop"
"""IPOPT's status of a solve stopped at the plan's deadline (:mod:`planner.compiled.deadline`)."""

INFEASIBLE_STATUSES = ("Infeasible_Problem_Detected", "Restoration_Failed", "Local_Infeasibility")


def explain_failure(
    scenario: Scenario, return_status: str, violations: dict[str, float]
) -> tuple[schemas.PlanStatus, str]:
    """Status and a reason in words for a plan whose every solve failed.

    ``violations`` is the largest violation per constraint group of the best
    failed attempt. The physical diagnoses come first; the violated group is
    the fallback.
    """
    if return_status == STOPPED_AT_DEADLINE:
        return "solver_failed", (
            "the solves were stopped at the deadline before one converged: give a longer "
            "deadline_s (or fewer nodes); this says nothing about whether the drop can be flown"
        )
    status_words = return_status.replace("_", " ").lower()
    worst = max(violations, key=lambda name: violations[name]) if violations else "unknown"
    if return_status not in INFEASIBLE_STATUSES and violations.get(worst, 1.0) <= 1e-2:
        return "solver_failed", (
            f"the solver stopped before converging ({status_words}); the "
            "scenario may be feasible: try again with more nodes or time"
        )
    reason = _headwind_diagnosis(scenario)
    if reason is None:
        h_min = scenario.constraints.min_clearance_m
        reason = {
            "clearance": f"the vehicle cannot pull out of the dive and keep the minimum "
            f"clearance of {h_min:g} m; start higher, carry less or allow a lower "
            "clearance",
            "ballistic": "no release point was found from which the payload falls onto the "
            "target; start further away or higher",
            "heading": "no heading inside the allowed sector works; widen the sector",
            "thrust_floor": "the dive needs less thrust than the flight stack's floor "
            "(vehicle.min_thrust_fraction) allows; start lower or further out, or lower "
            "the floor if the flight stack's MPC_THR_MIN is set lower",
            "pitch_rate": "the dive needs a faster pitch than the attitude controller's "
            "limit (vehicle.max_pitch_rate_deg_per_s); start further out",
            "obstacles": "the vehicle cannot dive, release and pull out clear of the "
            "obstacles by environment.obstacles.margin_m along this heading; start higher, "
            "from another bearing, or lower the margin",
        }.get(
            worst,
            "no dive-release-recover manoeuvre meets every constraint: the vehicle "
            "cannot reach the target, release and pull out above the clearance with its "
            "usable thrust; start higher, carry less or wait for less wind",
        )
    return "infeasible", f"{reason} (IPOPT: {status_words})"


def _headwind_diagnosis(scenario: Scenario) -> str | None:
    """Into a headwind the vehicle may not out-fly the wind without losing height."""
    heading = scenario.constraints.heading_deg
    if heading is None:
        return None
    v = scenario.vehicle
    plane = conditions(scenario.environment, heading)
    if plane.wind_along >= 0.0:
        return None
    k, thrust = v.drag_k_kg_per_m, v.usable_thrust_n
    limit = math.sqrt(max(thrust**2 - crosswind_drag(k, plane.wind_across) ** 2, 0.0))
    headwind = -plane.wind_along
    needed = math.hypot(k * headwind**2, scenario.loaded_mass_kg * GRAVITY_MPS2)
    if needed < 0.97 * limit:
        return None
    margin = scenario.start.altitude_m - scenario.constraints.min_clearance_m
    return (
        f"into a headwind of {headwind:.1f} m/s at heading {heading:.0f} deg the loaded "
        f"vehicle cannot fly level faster than the wind (it needs {needed:.1f} N of the "
        f"{limit:.1f} N it has) and only {margin:.1f} m of height above the clearance are "
        "left to trade for speed; turn downwind, start higher or wait for less wind"
    )
