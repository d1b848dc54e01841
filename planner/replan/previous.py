"""The plan a re-plan starts from: its manoeuvre at a fixed heading, its multipliers, its approach.

A re-plan keeps the previous plan's heading and starts from its solution.
That plan arrives in one of two forms: as a stored plan (``schemas.Plan``
as JSON, read at a process edge: its request is validated once here), or
as the :class:`~planner.report.result.PlanResult` this process just made
(the re-planning closed loop re-plans hundreds of times: nothing is
converted or validated again).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import TYPE_CHECKING, Any

import numpy as np

from planner.airspace.request import with_airspace
from planner.airspace.wind_profile import profile_kind
from planner.model.errors import ScenarioError
from planner.model.release import release_intervals
from planner.model.scenario import Scenario, VehicleState
from planner.ocp.layout import Layout, ProblemShape, layout_of
from planner.ocp.values import obstacle_slots
from planner.report.manoeuvre import Manoeuvre
from planner.report.result import PlanResult
from planner.terrain.site import PROFILE_SAMPLES

if TYPE_CHECKING:
    from planner.replan.lean import LeanReplan


@dataclass(frozen=True)
class Previous:
    """What a re-plan reads of the previous plan.

    ``manoeuvre`` is the plan on the fixed-heading problem of its heading; ``lam_w``
    and ``lam_g`` its multipliers; ``approach_times`` and ``approach_enu`` the times
    (s) and ENU positions (m) of its approach samples, where the vehicle is placed in
    time; ``heading_deg`` the heading the re-plan keeps.
    """

    manoeuvre: Manoeuvre
    lam_w: np.ndarray
    lam_g: np.ndarray
    approach_times: np.ndarray
    approach_enu: np.ndarray
    heading_deg: float
    plan_id: str | None = None

    @classmethod
    def of_plan(cls, plan: Mapping[str, Any]) -> Previous:
        """A stored plan (``schemas.Plan`` as JSON): its request validated, its manoeuvre
        rebuilt from its solution."""
        solution = _optimal_solution(plan.get("status"), plan.get("solution"))
        # Its obstacles about its target again: their counts are part of its shape.
        scenario = with_airspace(Scenario.from_dict(plan["request"]))
        shape = _fixed_shape(solution, scenario)
        w = np.asarray(solution["w"], dtype=float)
        manoeuvre = _manoeuvre(scenario, shape, w, float(plan["heading_deg"]))
        samples = plan["trajectory"]
        # The samples are in time order: those of the approach come first.
        count = bisect.bisect_left(samples, manoeuvre.release_time, key=lambda s: s["t_s"])
        return cls(
            manoeuvre,
            np.asarray(solution["lam_w"], dtype=float),
            np.asarray(solution["lam_g"], dtype=float),
            np.array([s["t_s"] for s in samples[:count]], dtype=float),
            np.array([s["position_m"] for s in samples[:count]], dtype=float).reshape(-1, 3),
            float(plan["heading_deg"]),
            plan.get("id"),
        )

    @classmethod
    def of_result(cls, result: PlanResult | LeanReplan) -> Previous:
        """A plan of this process, as it is (or a lean re-plan's): the approach's nodes
        are its samples."""
        raw, plan = result.raw, result.manoeuvre
        if result.status != "optimal" or raw is None or plan is None:
            _optimal_solution(result.status, None)
        assert raw is not None and plan is not None
        shape = replace(plan.shape, heading_free=False)
        manoeuvre = _manoeuvre(result.scenario, shape, raw.w, plan.heading_deg)
        e, n = manoeuvre.heading_xy
        before = plan.node_times < plan.release_time
        states = plan.states[before]
        enu = np.column_stack([states[:, 0] * e, states[:, 0] * n, states[:, 2]])
        return cls(manoeuvre, raw.lam_w, raw.lam_g, plan.node_times[before], enu, plan.heading_deg)


def _optimal_solution(status: Any, solution: Any) -> Any:
    """The solution of an optimal plan; a :class:`ScenarioError` for any other plan."""
    if status != "optimal" or not solution:
        raise ScenarioError(
            "plan",
            f"only an optimal plan with its solution can be re-planned; this one is "
            f"{status!r}: plan it afresh",
        )
    return solution


def _fixed_shape(solution: Mapping[str, Any], scenario: Scenario) -> ProblemShape:
    """The fixed-heading shape of a stored solution, checked against its request.

    A plan over a DEM flew a fixed heading's problem with the ground's profile (eq. 18):
    its request names the DEM, its solution does not say so."""
    samples = PROFILE_SAMPLES if scenario.environment.terrain.dem_id is not None else 0
    obstacles = obstacle_slots(scenario, False)  # the counts follow from the request
    free = ProblemShape(
        solution["release_model"],
        solution["approach"],
        solution["release"],
        solution["recovery"],
        bool(solution["heading_free"]),
        bool(solution.get("failsafe", False)),
        keep_out=bool(solution.get("keep_out", False)),
        terrain_samples=samples,
        wind_profile=profile_kind(scenario.environment.wind.profile),
        obstacle_polygons=obstacles[0],
        obstacle_segments=obstacles[1],
    )
    shape = replace(free, heading_free=False)
    release, nodes = scenario.payload.release, scenario.nodes
    expected = ProblemShape(
        release.model,
        nodes.approach,
        release_intervals(release, nodes.release),
        nodes.recovery,
        False,
        scenario.safety.stuck_payload,
        keep_out=scenario.fire_zone.keep_out,
        terrain_samples=samples,
        wind_profile=profile_kind(scenario.environment.wind.profile),
        obstacle_polygons=obstacles[0],
        obstacle_segments=obstacles[1],
    )
    if shape != expected:
        raise ScenarioError("plan.solution", "the stored solution does not match its request")
    return shape


def _manoeuvre(scenario: Scenario, shape: ProblemShape, w: np.ndarray, heading_deg: float):
    """The manoeuvre of solution ``w`` on the fixed-heading ``shape`` (a free heading's
    x_T, stored last, is cut off)."""
    psi = np.radians(heading_deg)
    parts = unpacked(np.asarray(w, dtype=float), shape)
    return Manoeuvre.from_parts(scenario, shape, parts, (float(np.sin(psi)), float(np.cos(psi))))


def state_in_plane(state: VehicleState, heading_xy) -> tuple[float, ...]:
    """(p_x, v_x, p_z, v_z, theta) of an ENU vehicle state in the plane of ``heading_xy``."""
    e, n = heading_xy
    x, y, z = (float(v) for v in state.position_m)
    ve, vn, vz = (float(v) for v in state.velocity_mps)
    return (x * e + y * n, ve * e + vn * n, z, vz, float(state.pitch_rad))


def time_along(previous: Previous, current: tuple[float, ...]) -> float:
    """Time of the previous plan's approach sample nearest to the current position."""
    plan = previous.manoeuvre
    e, n = plan.heading_xy
    release_x = plan.states[plan.release_node, 0]
    if current[0] >= release_x or previous.approach_times.size == 0:
        raise ScenarioError(
            "state.position_m",
            f"the vehicle is at or past the release point ({release_x:.1f} m along the run); "
            "the recovery is the tracker's to fly, not a re-plan's",
        )
    position = previous.approach_enu
    along = position[:, 0] * e + position[:, 1] * n
    i = int(np.argmin(np.hypot(along - current[0], position[:, 2] - current[2])))
    return float(previous.approach_times[i])


@lru_cache(maxsize=64)
def _layout(shape: ProblemShape) -> Layout:
    """The layout of ``shape``, built once (do not modify it)."""
    return layout_of(shape)


@lru_cache(maxsize=64)
def _slices(shape: ProblemShape) -> dict[str, tuple[slice, tuple[int, ...]]]:
    """Each block's slice of the flat vector and its shape: ``Layout.slice`` recomputes
    the size on every call, a tenth of a re-plan's Python before this."""
    return {
        name: (slice(start, start + math.prod(dims)), dims)
        for name, (start, dims) in _layout(shape).blocks.items()
    }


def block(w: np.ndarray, shape: ProblemShape, name: str) -> np.ndarray:
    """The block ``name`` of the flat vector ``w`` as a view (writes go into ``w``)."""
    where, dims = _slices(shape)[name]
    return w[where].reshape(dims)


def unpacked(w: np.ndarray, shape: ProblemShape) -> dict[str, np.ndarray]:
    """``w`` (at least ``shape``'s size; the rest is cut off) by block, as
    :meth:`Layout.unpack` does (views into ``w``)."""
    return {name: w[where].reshape(dims) for name, (where, dims) in _slices(shape).items()}
