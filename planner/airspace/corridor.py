"""A request's obstacles as the OCP sees them along one heading: numbers for its parameters.

The plan lies in the vertical plane T of its heading, so a node at ``p_x`` along
x_T is at ENU ``(p_x x_T, p_z)``. Along that line a polygon's horizontal signed
distance (negative inside) is a function of p_x alone, ``d(p_x)``: it is put in p as
a cubic spline (:func:`~planner.terrain.spline.profile_function`, fitted never above
the exact distance on a 5 cm mesh, so a row it satisfies is satisfied), with the
prism's top; a no-fly zone is a polygon whose top no vehicle reaches
(:data:`~planner.airspace.clearance.NO_TOP_M`). A power line enters as its segments'
3D end points and radius. So one compiled problem serves every site of the same
counts (:class:`Airspace.slots`) and every heading: the geometry is in p, not in the
problem's graph.

:class:`Airspace` holds the request's obstacles in ENU (:class:`SiteObstacles`) with
the margin, and answers what the heading search asks: which headings cannot be flown
(:meth:`Airspace.heading_problem`: the start inside or too near one, or the run from
the start to the target across a no-fly zone), and the parameters of one heading
(:meth:`Airspace.corridor`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

import numpy as np

from planner.airspace.clearance import NO_TOP_M, exact_clearance_m
from planner.airspace.distance_profile import OBSTACLE_SAMPLES, flat, profile_below
from planner.airspace.obstacles import NoFly, Prism, SiteObstacles, Wire
from planner.terrain.errors import ObstacleError
from planner.terrain.site import profile_range
from planner.terrain.spline import ProfileParameters

T = TypeVar("T")

MAX_POLYGONS = 8
MAX_SEGMENTS = 8
"""At most this many polygons and power-line segments near the manoeuvre enter a problem
(the nearest to its heading); more near it are refused."""
REACH_EXTRA_M = 10.0
"""An obstacle farther than the profile's reach plus the margin plus this from the target
cannot come near any heading's path, and enters no problem."""
SPARE_M = 5.0
"""An obstacle left out of a full problem must stay this much beyond the margin."""
DENSE_STEP_M = 0.25
"""m: the mesh on which the line's distances are first read (which obstacles, where)."""
KIND_OF = {Prism: "obstacle", Wire: "power_line", NoFly: "no_fly"}


@dataclass(frozen=True)
class Segment:
    """One straight piece of a power line (ENU metres) and the wire's radius."""

    wire: str
    a_m: np.ndarray
    b_m: np.ndarray
    radius_m: float


@dataclass(frozen=True)
class AirspaceParameters(Generic[T]):
    """The obstacles along one heading, in p: numbers (one heading) or symbols (a problem's).

    In p: the margin, then per polygon its distance profile (origin, step, coefficients)
    and its top, then per segment its two ENU end points and radius."""

    margin_m: T
    profiles: tuple[ProfileParameters[T], ...]
    tops_m: tuple[T, ...]
    segments: tuple[tuple[Any, Any, T], ...]
    """(a, b, radius): a and b are 3-vectors (numbers, or symbols)."""

    @staticmethod
    def size(polygons: int, segments: int) -> int:
        return 1 + polygons * (ProfileParameters.size(OBSTACLE_SAMPLES) + 1) + 7 * segments

    @classmethod
    def symbols(cls, p: Any, polygons: int, segments: int) -> AirspaceParameters[Any]:
        at = 1
        profiles, tops = [], []
        for _ in range(polygons):
            profiles.append(ProfileParameters.symbols(p[at:], OBSTACLE_SAMPLES))
            at += ProfileParameters.size(OBSTACLE_SAMPLES)
            tops.append(p[at])
            at += 1
        pieces = []
        for _ in range(segments):
            pieces.append((p[at : at + 3], p[at + 3 : at + 6], p[at + 6]))
            at += 7
        return cls(p[0], tuple(profiles), tuple(tops), tuple(pieces))

    def pack(self) -> np.ndarray:
        parts = [np.array([self.margin_m], dtype=float)]
        for profile, top in zip(self.profiles, self.tops_m, strict=True):
            parts += [profile.pack(), np.array([top], dtype=float)]
        for a, b, radius in self.segments:
            parts.append(np.array([*a, *b, radius], dtype=float))
        return np.concatenate(parts)


@dataclass(frozen=True, eq=False)
class Airspace:
    """A request's obstacles in ENU and the margin its plan keeps from them."""

    obstacles: SiteObstacles
    margin_m: float
    order: tuple[Prism | Wire | NoFly, ...]
    """Every obstacle in the request's order (what the plan reports)."""
    _corridors: dict[tuple, AirspaceParameters[float]] = field(default_factory=dict, repr=False)

    @property
    def polygons(self) -> tuple[Prism | NoFly, ...]:
        return tuple(o for o in self.order if not isinstance(o, Wire))

    @property
    def segments(self) -> tuple[Segment, ...]:
        return tuple(
            Segment(wire.name, a, b, wire.radius_m)
            for wire in self.obstacles.wires
            for a, b in zip(wire.points_m[:-1], wire.points_m[1:], strict=True)
        )

    def _reach_m(self, distance_m: float) -> float:
        lo, hi = profile_range(distance_m)
        return max(-lo, hi) + self.margin_m + REACH_EXTRA_M

    def _near(self, distance_m: float) -> tuple[list[Prism | NoFly], list[Segment]]:
        """The polygons and segments any heading's path could come near."""
        import shapely

        reach, origin = self._reach_m(distance_m), shapely.Point(0.0, 0.0)
        polygons = [o for o in self.polygons if o.polygon.distance(origin) < reach]
        segments = [
            s
            for s in self.segments
            if shapely.LineString([s.a_m[:2], s.b_m[:2]]).distance(origin) < reach + s.radius_m
        ]
        return polygons, segments

    def slots(self, distance_m: float) -> tuple[int, int]:
        """(polygons, segments) a problem of a start ``distance_m`` away carries."""
        polygons, segments = self._near(distance_m)
        return min(len(polygons), MAX_POLYGONS), min(len(segments), MAX_SEGMENTS)

    def corridor(
        self, heading_xy: tuple[float, float], distance_m: float
    ) -> AirspaceParameters[float]:
        """The parameters along ``heading_xy`` (cached): the nearest polygons' distance
        profiles and tops, the nearest segments."""
        key = (round(heading_xy[0], 12), round(heading_xy[1], 12), distance_m)
        if key not in self._corridors:
            self._corridors[key] = self._corridor(heading_xy, distance_m)
        return self._corridors[key]

    def _corridor(self, heading_xy, distance_m: float) -> AirspaceParameters[float]:
        import shapely

        lo, hi = profile_range(distance_m)
        dense = np.arange(lo, hi + DENSE_STEP_M / 2, DENSE_STEP_M)
        points = np.column_stack((dense * heading_xy[0], dense * heading_xy[1], dense * 0.0))
        polygons, segments = self._near(distance_m)
        n_poly, n_seg = self.slots(distance_m)
        distances = [exact_clearance_m(flat(o), points) for o in polygons]
        order = np.argsort([float(d.min()) for d in distances], kind="stable")
        self._check_left_out(
            [polygons[i].name for i in order[n_poly:]],
            [float(distances[i].min()) for i in order[n_poly:]],
        )
        chosen = sorted(order[:n_poly])  # the request's order among those kept
        profiles = tuple(
            profile_below(polygons[i], heading_xy, dense, distances[i], self.margin_m)
            for i in chosen
        )
        tops = tuple(_top(polygons[i]) for i in chosen)
        track = shapely.LineString([points[0, :2], points[-1, :2]])
        gaps = [
            track.distance(shapely.LineString([s.a_m[:2], s.b_m[:2]])) - s.radius_m
            for s in segments
        ]
        by_gap = np.argsort(gaps, kind="stable")
        self._check_left_out(
            [segments[i].wire for i in by_gap[n_seg:]], [gaps[i] for i in by_gap[n_seg:]]
        )
        pieces = tuple(
            (segments[i].a_m, segments[i].b_m, segments[i].radius_m) for i in sorted(by_gap[:n_seg])
        )
        return AirspaceParameters(self.margin_m, profiles, tops, pieces)

    def _check_left_out(self, names: list[str], distances_m: list[float]) -> None:
        for name, distance in zip(names, distances_m, strict=True):
            if distance < self.margin_m + SPARE_M:
                raise ObstacleError(
                    "environment.obstacles",
                    f"{name} is one obstacle too many near the path ({distance:.1f} m from "
                    f"its line): a plan keeps clear of at most {MAX_POLYGONS} polygons and "
                    f"{MAX_SEGMENTS} power-line segments within {self.margin_m + SPARE_M:g} m "
                    "of it; merge neighbouring obstacles into one polygon",
                    round(distance, 2),
                    MAX_POLYGONS,
                )

    def _crowded(self, he: float, hn: float, distance_m: float) -> str | None:
        """Words for more polygons or segments near the line of heading (he, hn) than a
        problem carries (:meth:`corridor` would refuse it), or None."""
        import shapely

        lo, hi = profile_range(distance_m)
        track = shapely.LineString([(lo * he, lo * hn), (hi * he, hi * hn)])
        within = self.margin_m + SPARE_M
        polygons, segments = self._near(distance_m)
        near = sum(track.distance(o.polygon) < within for o in polygons)
        wires = sum(
            track.distance(shapely.LineString([s.a_m[:2], s.b_m[:2]])) - s.radius_m < within
            for s in segments
        )
        return _too_many("polygons", near, MAX_POLYGONS, within) or _too_many(
            "power-line segments", wires, MAX_SEGMENTS, within
        )

    def heading_problem(self, heading_deg: float, distance_m: float, altitude_m: float):
        """Why ``heading_deg`` cannot be flown for these obstacles, as feasibility's
        ``(loc, message, value, limit)``, or None: the start within the margin of one,
        more obstacles near its line than a problem carries, or the straight run from the
        start to the target across a no-fly zone (a plan in plane T cannot go around
        it)."""
        rad = math.radians(heading_deg)
        he, hn = math.sin(rad), math.cos(rad)
        start = np.array([[-distance_m * he, -distance_m * hn, altitude_m]])
        for obstacle in self.order:
            clearance = float(exact_clearance_m(obstacle, start)[0])
            if clearance < self.margin_m:
                return (
                    "start.altitude_m",
                    f"at heading {heading_deg:.0f} deg the start is {clearance:.1f} m from "
                    f"{obstacle.name} ({KIND_OF[type(obstacle)]}), inside the margin of "
                    f"{self.margin_m:g} m (environment.obstacles.margin_m): start higher, "
                    "closer or from another bearing",
                    round(clearance, 2),
                    self.margin_m,
                )
        crowded = self._crowded(he, hn, distance_m)
        if crowded is not None:
            return (
                "environment.obstacles",
                f"at heading {heading_deg:.0f} deg {crowded}",
                None,
                MAX_POLYGONS,
            )
        run = np.linspace(-distance_m, 0.0, max(int(distance_m / DENSE_STEP_M), 2))
        line = np.column_stack((run * he, run * hn, run * 0.0))
        for zone in self.obstacles.no_fly:
            gap = exact_clearance_m(zone, line)
            if float(gap.min()) < self.margin_m:
                where = -float(run[int(np.argmin(gap))])
                return (
                    "environment.obstacles",
                    f"at heading {heading_deg:.0f} deg the run to the target crosses the "
                    f"no-fly zone {zone.name} (or comes within its margin of "
                    f"{self.margin_m:g} m) {where:.0f} m before the target: a plan flies "
                    "in the vertical plane of its heading and cannot go around it; choose "
                    "another heading or start",
                    round(float(gap.min()), 2),
                    self.margin_m,
                )
        return None


def _too_many(kind: str, near: int, most: int, within_m: float) -> str | None:
    if near <= most:
        return None
    return (
        f"{near} {kind} come within {within_m:g} m of the path's line; a plan keeps clear "
        f"of at most {most}: merge neighbouring obstacles into one, or choose another "
        "heading"
    )


def _top(obstacle: Prism | NoFly) -> float:
    return obstacle.top_m if isinstance(obstacle, Prism) else NO_TOP_M


def airspace_of(
    obstacles: SiteObstacles, collection_kinds: Sequence[str], margin_m: float
) -> Airspace:
    """The :class:`Airspace` of ``obstacles`` (from :func:`obstacles_in_enu`), the request's
    kinds in order (to list them in the request's order), and the margin."""
    queues: dict[str, list[Any]] = {
        "obstacle": list(obstacles.prisms),
        "power_line": list(obstacles.wires),
        "no_fly": list(obstacles.no_fly),
    }
    order = tuple(queues[kind].pop(0) for kind in collection_kinds)
    return Airspace(obstacles, margin_m, order)
