"""Where a plan is, in the plan: the DEM it flew over (its datum, and the terrain plane
checked against it), and the WGS84 start it was given."""

from __future__ import annotations

from typing import Any

from planner.model.scenario import Scenario
from planner.report.manoeuvre import Manoeuvre
from planner.terrain.site import PROFILE_SAMPLES


def site_dict(plan: Manoeuvre) -> dict[str, Any] | None:
    """``schemas.SiteReport`` of a plan over a DEM (None on the plane): whether the same
    plan on the request's plane, keeping h_min above it, would meet the DEM along the
    heading (:func:`planner.terrain.plane.plane_against_dem`)."""
    scenario = plan.scenario
    site = scenario.site
    if site is None:
        return None
    check = site.plane_check(plan.heading_xy, scenario)
    return {
        "dem_id": site.dem_id,
        "vertical_datum": site.datum,
        "target_ground_m": site.surface.target_height.value_m,
        "ground_samples": PROFILE_SAMPLES,
        "plane_would_hit": not check.clear,
        "plane_check": check.describe(),
        "plane_strikes": [
            {
                "from_m": s.px_from_m,
                "to_m": s.px_to_m,
                "worst_m": s.worst_px_m,
                "depth_m": s.depth_m,
            }
            for s in check.strikes
        ],
    }


def start_conversion(scenario: Scenario) -> dict[str, Any] | None:
    """``schemas.StartConversion``: the WGS84 start or bearing the request gave and the ENU
    fields the plan flew from it (its request has those); None for an ENU start."""
    given = scenario.start_given
    if given is None:
        return None
    return {
        "position": given["position"],
        "bearing_from_target_deg": given["bearing_from_target_deg"],
        "distance_m": scenario.start.distance_m,
        "altitude_m": scenario.start.altitude_m,
        "heading_deg": scenario.constraints.heading_deg,
        "notes": list(given["notes"]),
    }
