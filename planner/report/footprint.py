"""Where the released payload lands: first and last parcel, centroid, spread.

For the gradual models the paper aims the first parcel; the rest lands
further along the run. Each release interval's parcel (the mass lost over
it) is placed midway between the landing points of parcels released at its
two ends, as in the centroid constraint of :mod:`planner.ocp.problem`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.report.manoeuvre import Manoeuvre


@dataclass(frozen=True)
class Footprint:
    aim: str
    parcels_px: list[float]  # landing p_x along x_T of each parcel
    parcel_mass: list[float]
    first_px: float
    last_px: float
    centroid_px: float
    spread_m: float
    length_m: float


def planned_footprint(plan: Manoeuvre) -> Footprint:
    """The planned parcels' landings on the plan's ground (the plane, or where each arc
    meets the DEM's raster along the heading)."""
    ground = plan.ground
    k0, n_rel = plan.release_node, plan.shape.release

    def lands(k: int) -> float:
        px, vx, pz, vz, _ = plan.states[k]
        return float(ground.landing_px(px, vx, pz, vz))

    aim = plan.scenario.payload.release.aim
    if n_rel == 0:
        x = lands(k0)
        return Footprint(aim, [x], [plan.scenario.payload.mass_kg], x, x, x, 0.0, 0.0)
    ends = [lands(k0 + j) for j in range(n_rel + 1)]
    masses = [float(plan.node_mass[k0 + j] - plan.node_mass[k0 + j + 1]) for j in range(n_rel)]
    parcels = [0.5 * (ends[j] + ends[j + 1]) for j in range(n_rel)]
    total = sum(masses)
    weights = np.array(masses) / total if total > 0 else np.full(n_rel, 1.0 / n_rel)
    centroid = float(np.dot(weights, parcels))
    # Distances along the ground: the plane's stretch, or the DEM's at the centroid.
    stretch = math.sqrt(1.0 + float(ground.slope(centroid)) ** 2)
    spread = float(math.sqrt(np.dot(weights, (np.array(parcels) - centroid) ** 2))) * stretch
    return Footprint(
        aim, parcels, masses, ends[0], ends[-1], centroid, spread, abs(ends[-1] - ends[0]) * stretch
    )


def on_terrain(plan: Manoeuvre, px: float) -> list[float]:
    """ENU point of the ground (the terrain plane, or the DEM's raster) at p_x along the run."""
    e, n = plan.heading_xy
    return [px * e, px * n, float(plan.ground.exact_m(px))]
