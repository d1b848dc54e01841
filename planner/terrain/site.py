"""A DEM as the ground a plan flies over: its profile along a heading, for the OCP and the checks.

The plan lies in the vertical plane T of its heading, so all of the DEM a plan
meets is the ground's height along x_T, ``h(p_x)``. :class:`Site` holds the raw
raster about the target (:class:`~planner.terrain.surface.Surface`) and gives:

- :meth:`Site.profile`: the solver's ground along a heading, the cubic spline of
  :func:`~planner.terrain.spline.profile_function` with :data:`PROFILE_SAMPLES`
  coefficients (one compiled problem serves every site and heading). Each sample is
  the highest raw ground within :data:`DILATION_M` either side (a dilation), and the
  samples next to where the spline still dips below the raw ground on a 0.25 m mesh
  are lifted by the dip (a few rounds; what is left then lifts it all): the OCP's
  h(p_x) is never below the raster along the line, so clearance H of eq. 18 kept at
  the nodes keeps the real ground clear between them too (the path between two nodes
  1-3 m apart sags by centimetres against the dilated crest).
- :meth:`Site.line`: the raw ground along a heading for the verifier and the Monte
  Carlo (:class:`DemLine`): bilinear on the raster at full resolution.

The dilation makes the plan conservative by :data:`DILATION_M` horizontally: a
ridge is treated as 2 m wider than it is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from planner.model.ballistics import landing_along_plane
from planner.model.constants import GRAVITY_MPS2
from planner.model.scenario import Scenario, Terrain
from planner.terrain.dem import Dem
from planner.terrain.errors import CoverageError
from planner.terrain.plane import PlaneCheck, plane_against_dem
from planner.terrain.spline import ProfileParameters, fit_coefficients
from planner.terrain.surface import Surface, surface_about

PROFILE_SAMPLES = 48
"""Coefficients of the OCP's ground profile: a shape's size, the same for every site."""
BEHIND_MARGIN_M = 15.0
"""The profile reaches this far behind the start."""
BEYOND_MIN_M = 60.0
"""The profile reaches at least this far past the target (the recovery; beyond, the
ground keeps the edge's height)."""
DILATION_M = 1.0
"""m: each profile sample is the highest raw ground this far either side of it: the
ground a node's neighbours fly over (the approach's nodes are 0.5-3 m apart), so that a
crest between two nodes is not missed by the sag of the path between them."""
LOCAL_LIFTS = 4
"""Rounds of lifting the samples next to where the spline dips below the raster; what is
left after them lifts the whole profile."""
DENSE_STEP_M = 0.25
"""m: the mesh on which the profile is checked against the raw ground and lifted."""
LINE_STEP_M = 0.05
"""m: the raw ground along a heading is sampled this finely for :meth:`DemLine.height_m`
(bilinear along a line is quadratic in each pixel: the chord errs by micrometres)."""
RING_STEPS = 720
"""Bearings (every 0.5 deg) at which the ground under a start is read at once."""
FALL_STEP_S = 0.002
"""s: the ballistic arc's step when its meeting with the ground is searched."""


def profile_range(distance_m: float) -> tuple[float, float]:
    """(p_x from, p_x to) of the profile of a start ``distance_m`` behind the target."""
    return -(distance_m + BEHIND_MARGIN_M), max(BEYOND_MIN_M, distance_m)


@dataclass(frozen=True, eq=False)
class DemLine:
    """The raw DEM along one heading: heights (m above the target's ground) at p_x."""

    surface: Surface
    heading_xy: tuple[float, float]
    px_m: np.ndarray
    """The line's samples (every :data:`LINE_STEP_M`)."""
    ground_m: np.ndarray
    slope_of: np.ndarray = field(default_factory=lambda: np.zeros(0))
    """dh/dp_x at the samples (:meth:`Site.line` computes it once)."""

    def exact_m(self, px: Any) -> np.ndarray:
        """The raster's own bilinear height under p_x (each point through the CRS)."""
        px = np.asarray(px, dtype=float)
        e, n = self.heading_xy
        return np.asarray(self.surface.height_m(px * e, px * n), dtype=float)

    def height_m(self, px: Any) -> np.ndarray:
        """The ground under p_x from the line's samples (off them: the edge's height)."""
        return np.interp(np.asarray(px, dtype=float), self.px_m, self.ground_m)

    def slope(self, px: Any) -> np.ndarray:
        """dh/dp_x under p_x (the raster's slope along the heading)."""
        return np.interp(np.asarray(px, dtype=float), self.px_m, self.slope_of)

    def distance_m(self, px: float) -> float:
        """From the target to the raster's point under p_x (straight, in plane T)."""
        return math.hypot(px, float(self.height_m(px)))

    def landing_px(self, px: Any, vx: Any, pz: Any, vz: Any) -> Any:
        """Where ideal ballistic parcels released at (p_x, v_x, p_z, v_z) first meet the
        ground (p_x along x_T): the arc of G, ``p_z + v_z t - g t^2 / 2 = h(p_x + v_x t)``,
        stepped at :data:`FALL_STEP_S` and the crossing interpolated; vectorised."""
        px_given = px
        px, vx, pz, vz = (np.atleast_1d(np.asarray(a, dtype=float)) for a in (px, vx, pz, vz))
        low = float(self.ground_m.min())
        disc = vz * vz + 2.0 * GRAVITY_MPS2 * np.maximum(pz - low, 0.0)
        t_end = float(np.max((vz + np.sqrt(disc)) / GRAVITY_MPS2)) + FALL_STEP_S
        t = np.arange(0.0, t_end + FALL_STEP_S, FALL_STEP_S)
        x = px[:, None] + vx[:, None] * t[None, :]
        above = pz[:, None] + vz[:, None] * t - 0.5 * GRAVITY_MPS2 * t * t - self.height_m(x)
        below = above <= 0.0
        first = np.where(below.any(axis=1), np.argmax(below, axis=1), len(t) - 1)
        first = np.maximum(first, 1)
        rows = np.arange(len(px))
        a0, a1 = above[rows, first - 1], above[rows, first]
        share = np.where(a0 != a1, a0 / np.where(a0 != a1, a0 - a1, 1.0), 1.0)
        landed = x[rows, first - 1] + share * (x[rows, first] - x[rows, first - 1])
        return float(landed[0]) if np.ndim(px_given) == 0 else landed


@dataclass(frozen=True)
class PlaneLine:
    """The terrain plane along one heading (the default ground): ``h = p_x (x_T . r)``."""

    rise: float

    def exact_m(self, px: Any) -> np.ndarray:
        return np.asarray(px, dtype=float) * self.rise

    height_m = exact_m

    def slope(self, px: Any) -> np.ndarray:
        return np.full(np.shape(px), self.rise)

    def landing_px(self, px: Any, vx: Any, pz: Any, vz: Any) -> Any:
        """Where parcels land on the plane (a float for floats, else an array)."""
        if np.ndim(px) == 0:
            return float(landing_along_plane(float(px), float(vx), float(pz), float(vz), self.rise))
        rows = zip(*(np.ravel(a) for a in (px, vx, pz, vz)), strict=True)
        return np.array([float(landing_along_plane(a, b, c, d, self.rise)) for a, b, c, d in rows])

    def distance_m(self, px: float) -> float:
        """From the target to the ground's point under p_x, along the plane."""
        return abs(px) * math.sqrt(1.0 + self.rise * self.rise)


Ground = PlaneLine | DemLine


def ground_line(scenario: Scenario, heading_xy: tuple[float, float], rise: float) -> Ground:
    """The ground under plane T of ``heading_xy``: the scenario's DEM, or its plane."""
    if scenario.site is None:
        return PlaneLine(float(rise))
    return scenario.site.line(heading_xy, scenario.start.distance_m)


@dataclass(frozen=True, eq=False)
class Site:
    """The DEM a request names, about its target: the ground every part of a DEM plan uses."""

    dem_id: str
    surface: Surface
    _lines: dict[tuple[float, float], DemLine] = field(default_factory=dict, repr=False)
    _profiles: dict[tuple, ProfileParameters[float]] = field(default_factory=dict, repr=False)
    _rings: dict[float, np.ndarray] = field(default_factory=dict, repr=False)

    @property
    def datum(self) -> str:
        return str(self.surface.dem.vertical_datum)

    def line(self, heading_xy: tuple[float, float], distance_m: float) -> DemLine:
        """The raw ground along ``heading_xy`` over the profile's range (cached)."""
        key = (round(heading_xy[0], 12), round(heading_xy[1], 12))
        if key not in self._lines:
            lo, hi = profile_range(distance_m)
            px = np.arange(lo, hi + LINE_STEP_M / 2, LINE_STEP_M)
            line = DemLine(self.surface, heading_xy, px, np.zeros(0))
            ground = line.exact_m(px)
            if not np.isfinite(ground).all():
                raise _short_of(self.surface, heading_xy, px, ground)
            slope = np.gradient(ground, px)
            self._lines[key] = DemLine(self.surface, heading_xy, px, ground, slope)
        return self._lines[key]

    def profile(
        self, heading_xy: tuple[float, float], distance_m: float
    ) -> ProfileParameters[float]:
        """The OCP's ground along ``heading_xy`` (module docstring): never below the raster."""
        key = (round(heading_xy[0], 12), round(heading_xy[1], 12), distance_m)
        if key not in self._profiles:
            self._profiles[key] = _dilated_profile(self.line(heading_xy, distance_m))
        return self._profiles[key]

    def enu_ground(self, positions: np.ndarray) -> np.ndarray:
        """The raster's height under ENU positions (n x 3), at any heading."""
        positions = np.asarray(positions, dtype=float)
        return np.asarray(self.surface.height_m(positions[:, 0], positions[:, 1]), float)

    def ground_behind_m(self, heading_deg: float, distance_m: float) -> float:
        """The raster's height under the start ``distance_m`` behind the target along
        ``heading_deg`` (NaN off it): from a ring of :data:`RING_STEPS` bearings read at
        once, interpolated (the feasibility checks ask it for every allowed heading)."""
        if distance_m not in self._rings:
            bearings = np.radians(np.arange(RING_STEPS) * 360.0 / RING_STEPS)
            east, north = -distance_m * np.sin(bearings), -distance_m * np.cos(bearings)
            self._rings[distance_m] = np.asarray(self.surface.height_m(east, north), float)
        ring = self._rings[distance_m]
        step = 360.0 / RING_STEPS
        at = (heading_deg % 360.0) / step
        i = int(math.floor(at)) % RING_STEPS
        share = at - math.floor(at)
        return float((1.0 - share) * ring[i] + share * ring[(i + 1) % RING_STEPS])

    def plane_check(self, heading_xy: tuple[float, float], scenario: Scenario) -> PlaneCheck:
        """plane.py's check: would a plan keeping h_min above the request's plane (level
        with a DEM) meet this DEM along the heading?"""
        _, hi = profile_range(scenario.start.distance_m)
        line = self.line(heading_xy, scenario.start.distance_m)
        heading_deg = math.degrees(math.atan2(heading_xy[0], heading_xy[1])) % 360.0
        plane = scenario.environment.terrain
        return plane_against_dem(
            _OnLine(line),
            Terrain(plane.grade_percent, plane.uphill_bearing_deg),
            heading_deg,
            scenario.constraints.min_clearance_m,
            -scenario.start.distance_m,
            hi,
        )


@dataclass(frozen=True)
class _OnLine:
    """A line's samples as a surface over (east, north) on the line itself."""

    line: DemLine

    def height_m(self, east, north) -> np.ndarray:
        e, n = self.line.heading_xy
        return self.line.height_m(np.asarray(east) * e + np.asarray(north) * n)


def _dilated_profile(line: DemLine) -> ProfileParameters[float]:
    lo, hi = float(line.px_m[0]), float(line.px_m[-1])
    step = (hi - lo) / (PROFILE_SAMPLES - 1)
    nodes = lo + step * np.arange(PROFILE_SAMPLES)
    half = int(round(DILATION_M / LINE_STEP_M))
    ground = line.ground_m
    index = np.round((nodes - lo) / LINE_STEP_M).astype(int)
    values = np.array(
        [ground[max(i - half, 0) : min(i + half, len(ground) - 1) + 1].max() for i in index]
    )
    dense = np.arange(lo, hi, DENSE_STEP_M)
    raw = line.height_m(dense)
    nearest = np.clip(np.round((dense - lo) / step).astype(int), 0, PROFILE_SAMPLES - 1)
    for _ in range(LOCAL_LIFTS):
        # Where the spline dips below the raster, lift the samples next to the dip.
        profile = ProfileParameters(lo, step, fit_coefficients(values))
        below = np.maximum(raw - np.asarray(profile.height_m(dense)), 0.0)
        lift = np.zeros(PROFILE_SAMPLES)
        np.maximum.at(lift, nearest, below)
        if not lift.any():
            return profile
        values = values + np.maximum(lift, np.maximum(np.roll(lift, 1), np.roll(lift, -1)))
    profile = ProfileParameters(lo, step, fit_coefficients(values))
    deficit = float(np.max(raw - np.asarray(profile.height_m(dense))))
    if deficit > 0.0:
        # The B-spline's basis sums to one: the same lift of every coefficient lifts it.
        profile = ProfileParameters(lo, step, profile.coefficients + deficit)
    return profile


def _short_of(surface: Surface, heading_xy, px: np.ndarray, ground: np.ndarray) -> CoverageError:
    gaps = ~np.isfinite(ground)
    before = px[gaps & (px < 0)]
    after = px[gaps & (px >= 0)]
    parts = []
    if before.size:
        parts.append(f"{-before.max():.0f} m before the target")
    if after.size:
        parts.append(f"{after.min():.0f} m past it")
    return CoverageError(
        "environment.terrain.dem_id",
        "the DEM has no height along the approach and recovery from "
        + " and from ".join(parts)
        + f" (the plan needs {-px[0]:.0f} m before the target to {px[-1]:.0f} m past it): "
        "give a DEM that covers them, or start closer",
        None,
        {"before_m": round(float(-px[0]), 1), "past_m": round(float(px[-1]), 1)},
    )


def site_of(scenario: Scenario, dem: Dem) -> Site:
    """The site of ``scenario``'s target on ``dem`` (the target's WGS84 position is needed).

    Raises
    ------
    CoverageError
        When the DEM has no height at the target.
    """
    target = scenario.target
    if target is None:
        raise CoverageError(
            "target",
            "a DEM needs the target's WGS84 position (target.lat_deg, target.lon_deg) to put "
            "the plan on it: give the request's target",
            None,
        )
    dem_id = scenario.environment.terrain.dem_id or dem.name
    return Site(dem_id, surface_about(dem, target.lat_deg, target.lon_deg))
