"""Physics checks on a scenario before any solver runs.

Each failure is a :class:`ScenarioError` naming the field to change, the
value and the limit, in the operator's terms: a vehicle that cannot hover
with its payload, a crosswind whose drag eats the usable thrust (eq. 7), a
start below the clearance or under the terrain.
"""

from __future__ import annotations

import math

from planner.constants import GRAVITY_MPS2
from planner.environment import conditions, crosswind_drag
from planner.errors import ScenarioError
from planner.scenario import Scenario


def check_scenario(scenario: Scenario) -> None:
    """Raise :class:`ScenarioError` if no heading allowed can be flown at all."""
    vehicle = scenario.vehicle
    thrust = vehicle.usable_thrust_n
    weight = scenario.loaded_mass_kg * GRAVITY_MPS2
    if thrust <= weight:
        lightest = thrust / GRAVITY_MPS2 - vehicle.mass_kg
        hint = (f"use a payload below {lightest:.2f} kg" if lightest > 0
                else "raise vehicle.max_thrust_n or usable_thrust_fraction")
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
