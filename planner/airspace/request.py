"""A scenario's ``environment.obstacles`` put about its target: :func:`with_airspace`."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

import schemas
from planner.airspace.corridor import airspace_of
from planner.airspace.obstacles import obstacles_in_enu
from planner.model.environment import terrain_gradient
from planner.model.errors import ScenarioError
from planner.model.scenario import Scenario
from planner.terrain.coordinates import Origin
from planner.terrain.errors import SiteError


def with_airspace(scenario: Scenario) -> Scenario:
    """``scenario`` with its obstacles in ENU (``scenario.airspace``), or as it is without
    them. Heights stand on the site's DEM (``scenario.site``) or on the terrain plane.

    Raises
    ------
    ScenarioError
        Naming the feature (``environment.obstacles.features.N``) that cannot be used, or
        ``target`` when the request has none to put the obstacles about.
    """
    collection = scenario.environment.obstacles
    if scenario.airspace is not None or not (collection and collection.get("features")):
        return scenario
    target = scenario.target
    if target is None:
        raise ScenarioError(
            "target",
            "obstacles are WGS84 positions: give the target's WGS84 position (target.lat_deg, "
            "target.lon_deg) to put them about it",
            None,
            None,
        )
    obstacles = schemas.Obstacles.model_validate(collection)
    if scenario.site is not None:
        origin, ground = scenario.site.surface.origin, scenario.site.surface.height_m
    else:
        origin = Origin(target.lat_deg, target.lon_deg)
        ge, gn = terrain_gradient(scenario.environment.terrain)

        def ground(east: np.ndarray, north: np.ndarray) -> np.ndarray:
            return ge * np.asarray(east, dtype=float) + gn * np.asarray(north, dtype=float)

    try:
        enu = obstacles_in_enu(obstacles, origin, ground)
    except SiteError as exc:
        raise ScenarioError(exc.loc, exc.message, exc.value, exc.limit) from None
    kinds = [f.properties.kind for f in obstacles.features]
    return replace(scenario, airspace=airspace_of(enu, kinds, obstacles.margin_m))
