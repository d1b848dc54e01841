"""A solved manoeuvre in physical terms: nodes, times, masses, heading.

:class:`Manoeuvre` decodes the flat NLP solution of :mod:`planner.ocp.problem` once,
so that verification, sampling and the result never index into it again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from planner.airspace.wind_profile import profile_values, profile_wind
from planner.model.dynamics import crosswind_drag_force
from planner.model.environment import (
    InPlane,
    bearing_deg,
    in_plane,
    in_plane_thrust_limit,
    terrain_gradient,
    wind_velocity,
)
from planner.model.scenario import Scenario
from planner.ocp.layout import ProblemShape, RawSolution
from planner.terrain.site import Ground, PlaneLine, ground_line


@dataclass(frozen=True)
class Manoeuvre:
    """The planned dive-release-recover in plane T.

    Attributes
    ----------
    heading_xy : x_T = (east, north), unit.
    states : (N+1, 5) X at the nodes.
    controls : (N, 2) (theta_ref, u), u the share of the in-plane thrust limit.
    node_times : (N+1,) node times from the start (s).
    stage_names : (N,) the stage of each interval.
    node_mass : (N+1,) total mass at each node (kg), as planned (eq. 17); at a
        node with a mass step (the immediate model's release node, eq. 8), the
        mass just before it.
    interval_mass : (N,) total mass at the start of each interval (kg).
    release_variables : the release model's node variables at the release nodes
        (the bucket's s), by name.
    thrust_limit : in-plane thrust limit of eq. 7 for this heading (N), with eq. 13's
        crosswind drag (with eq. 2's it depends on the airspeed: :meth:`in_plane_limit`).
    fall_time : t_ff of the aimed parcel (s).
    failsafe : the stuck-payload branch as a manoeuvre of its own (the approach, then
        from the release node the branch's nodes and controls, full mass throughout),
        or None without the branch.
    """

    scenario: Scenario
    shape: ProblemShape
    heading_xy: tuple[float, float]
    plane: InPlane
    states: np.ndarray
    controls: np.ndarray
    node_times: np.ndarray
    stage_names: tuple[str, ...]
    node_mass: np.ndarray
    interval_mass: np.ndarray
    release_variables: dict[str, np.ndarray]
    thrust_limit: float
    fall_time: float
    cost: float
    failsafe: Manoeuvre | None = None
    usable_thrust: float = float("nan")
    """f_th bar as the plan was solved with (N): a risk-bounded round's reduced one stays
    the plan's when the manoeuvre is reported with the request's scenario."""
    ground: Ground = field(default_factory=lambda: PlaneLine(0.0))
    """The ground under plane T (:func:`planner.terrain.site.ground_line`): the terrain
    plane, or the DEM's raster along the heading."""

    @classmethod
    def from_solution(
        cls, scenario: Scenario, raw: RawSolution, heading_xy: tuple[float, float] | None = None
    ) -> Manoeuvre:
        return cls.from_parts(scenario, raw.shape, raw.parts, heading_xy, raw.cost)

    @classmethod
    def from_parts(
        cls,
        scenario: Scenario,
        shape: ProblemShape,
        parts: dict[str, np.ndarray],
        heading_xy: tuple[float, float] | None = None,
        cost: float = float("nan"),
    ) -> Manoeuvre:
        """The manoeuvre of NLP solution blocks ``parts`` (see :class:`planner.ocp.Layout`)."""
        if shape.heading_free:
            he, hn = parts["heading"]
            norm = math.hypot(he, hn)
            heading_xy = (he / norm, hn / norm)
        assert heading_xy is not None
        plane = in_plane(
            wind_velocity(scenario.environment.wind),
            terrain_gradient(scenario.environment.terrain),
            heading_xy,
        )
        v = scenario.vehicle
        thrust_limit = in_plane_thrust_limit(
            v.usable_thrust_n, v.drag_k_kg_per_m, plane.wind_across
        )
        steps, names = [], []
        for (name, count), tau in zip(shape.stages, parts["tau"], strict=True):
            steps += [tau / count] * count
            names += [name] * count
        node_times = np.concatenate([[0.0], np.cumsum(steps)])
        m_uav, m_p = v.mass_kg, scenario.payload.mass_kg
        mass = np.full(shape.intervals + 1, m_uav)
        mass[: shape.release_node + 1] = m_uav + m_p
        release = scenario.payload.release
        variables = {
            name: np.asarray(parts[name], dtype=float) for name in type(release).node_variables
        }
        # The release nodes k0..k0+N_rel carry the model's payload; so does the interval
        # each starts (after a mass step there, less than at the node).
        release_nodes = slice(shape.release_node, shape.release_node + shape.release + 1)
        elapsed = node_times[release_nodes] - node_times[shape.release_node]
        at_nodes, over_intervals = release.release_payloads(m_p, elapsed, variables)
        mass[release_nodes] = m_uav + at_nodes
        interval_mass = mass[:-1].copy()
        interval_mass[release_nodes] = m_uav + over_intervals
        nominal = cls(
            scenario=scenario,
            shape=shape,
            heading_xy=heading_xy,
            plane=plane,
            states=parts["X"].copy(),
            controls=parts["U"].copy(),
            node_times=node_times,
            stage_names=tuple(names),
            node_mass=mass,
            interval_mass=interval_mass,
            release_variables=variables,
            thrust_limit=float(thrust_limit),
            fall_time=float(parts["t_ff"][0]),
            cost=cost,
            usable_thrust=v.usable_thrust_n,
            ground=ground_line(scenario, heading_xy, plane.rise),
        )
        return replace(nominal, failsafe=_branch(nominal, parts)) if shape.failsafe else nominal

    def with_scenario(self, scenario: Scenario) -> Manoeuvre:
        """This plan, and its branch, reported with ``scenario`` (a risk-bounded round's
        plan with the request's own clearance and thrust; the solve's limits stay)."""
        branch = None if self.failsafe is None else replace(self.failsafe, scenario=scenario)
        return replace(self, scenario=scenario, failsafe=branch)

    @property
    def intervals(self) -> int:
        """Shooting intervals flown (the branch's: the approach's and its own)."""
        return len(self.controls)

    # -- derived figures ------------------------------------------------------

    @property
    def heading_deg(self) -> float:
        return bearing_deg(*self.heading_xy)

    @property
    def release_node(self) -> int:
        return self.shape.release_node

    @property
    def release_time(self) -> float:
        return float(self.node_times[self.release_node])

    @property
    def release_end_time(self) -> float:
        return float(self.node_times[self.release_node + self.shape.release])

    @property
    def final_time(self) -> float:
        return float(self.node_times[-1])

    def stage_bounds(self) -> list[tuple[str, float, float, int]]:
        out, node = [], 0
        for name, count in self.shape.stages:
            out.append(
                (name, float(self.node_times[node]), float(self.node_times[node + count]), count)
            )
            node += count
        return out

    def thrust_n(self, u: float) -> float:
        """Total thrust f_th for a control u: in-plane part plus the crosswind's (eq. 7)."""
        v = self.scenario.vehicle
        across = v.drag_k_kg_per_m * self.plane.wind_across**2
        return math.hypot(u * self.thrust_limit, across)

    @property
    def drag_vector(self) -> float:
        """1 when the plan is made with eq. 2's vector drag, 0 with eq. 13's per axis."""
        return 1.0 if self.scenario.vehicle.drag_model == "vector" else 0.0

    @property
    def profiled(self) -> bool:
        """Whether the wind changes with height (``ProblemShape.wind_profile``)."""
        return bool(self.shape.wind_profile)

    def air_at(self, px: Any, pz: Any) -> InPlane:
        """The wind in plane T at (p_x, p_z) (numbers or arrays): :attr:`plane` for the
        uniform wind; a profile's at the height above the ground (:attr:`ground`, the plane
        or the DEM's raster along the heading), parallel to the terrain as the OCP's is."""
        if not self.profiled:
            return self.plane
        wind = self.scenario.environment.wind
        height = np.asarray(pz, dtype=float) - self.ground.height_m(px)
        reference = wind_velocity(wind)
        horizontal = profile_wind(
            self.shape.wind_profile, profile_values(wind.profile), reference, height
        )
        gradient = terrain_gradient(self.scenario.environment.terrain)
        return in_plane(horizontal, gradient, self.heading_xy)

    def crosswind_drag_n(self, states: np.ndarray) -> np.ndarray:
        """D, the crosswind drag the roll holds (eq. 7), at ``states`` (n, 5): constant with
        eq. 13, growing with the airspeed with eq. 2 (and with a profile, the crosswind of
        each state's height)."""
        p, v = self.air_at(states[:, 0], states[:, 2]), self.scenario.vehicle
        return np.broadcast_to(
            crosswind_drag_force(
                v.drag_k_kg_per_m,
                states[:, 1],
                states[:, 3],
                p.wind_along,
                p.wind_across,
                p.wind_vertical,
                self.drag_vector,
                ops=np,
            ),
            (len(states),),
        )

    def in_plane_limit(self, states: np.ndarray, crosswind: np.ndarray | None = None) -> np.ndarray:
        """c = sqrt(f^2 - D^2), the in-plane thrust limit of eq. 7 at ``states`` (n, 5)
        (:attr:`thrust_limit` with eq. 13); ``crosswind``: D at them, when the caller has
        it (:meth:`crosswind_drag_n`'s numbers)."""
        if not self.drag_vector and not self.profiled:
            return np.full(len(states), self.thrust_limit)
        f = self.usable_thrust
        drag = self.crosswind_drag_n(states) if crosswind is None else crosswind
        return np.sqrt(np.maximum(f * f - drag * drag, 1e-9))

    def interval_thrust(self) -> tuple[np.ndarray, np.ndarray]:
        """(in-plane, total) thrust of each interval at its start node (N, N): u c and
        sqrt((u c)^2 + D^2) of eq. 7."""
        states = self.states[:-1]
        in_plane = self.controls[:, 1] * self.in_plane_limit(states)
        return in_plane, np.hypot(in_plane, self.crosswind_drag_n(states))

    def to_enu(self, px: float, pz: float) -> list[float]:
        e, n = self.heading_xy
        return [px * e, px * n, pz]

    def velocity_enu(self, vx: float, vz: float) -> list[float]:
        e, n = self.heading_xy
        return [vx * e, vx * n, vz]


def _branch(nominal: Manoeuvre, parts: dict[str, np.ndarray]) -> Manoeuvre:
    """The stuck-payload branch of ``nominal``: its approach up to X[k_rel], then the
    branch's nodes XF and controls UF over tau_F, the whole payload aboard."""
    k, n = nominal.release_node, len(parts["UF"])
    t_rel = nominal.node_times[k]
    steps = np.full(n, float(parts["tau_F"][0]) / n)
    loaded = nominal.scenario.vehicle.mass_kg + nominal.scenario.payload.mass_kg
    return replace(
        nominal,
        states=np.vstack([nominal.states[: k + 1], parts["XF"]]),
        controls=np.vstack([nominal.controls[:k], parts["UF"]]),
        node_times=np.concatenate([nominal.node_times[: k + 1], t_rel + np.cumsum(steps)]),
        stage_names=nominal.stage_names[:k] + ("failsafe",) * n,
        node_mass=np.full(k + n + 1, loaded),
        interval_mass=np.full(k + n, loaded),
        failsafe=None,
    )
