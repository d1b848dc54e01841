"""The planner: compiled problems, the heading search, verification, the result.

A :class:`Planner` owns the compiled :class:`~planner.ocp.DropProblem` of each
shape it has met (release model, node counts, heading mode) and reuses them
for every scenario. It is not thread-safe (CasADi and IPOPT are not): give
each worker process its own.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import asdict, dataclass, replace
from typing import Any

from planner.envelope import vehicle_envelope
from planner.environment import terrain_gradient, unit_vector, wind_velocity
from planner.feasibility import check_scenario, explain_failure, heading_problem
from planner.footprint import planned_footprint
from planner.guess import envelope_guess
from planner.heading import in_sector, local_minima, sweep_headings, window, window_parameters
from planner.manoeuvre import Manoeuvre
from planner.ocp import DropProblem, ProblemShape, RawSolution
from planner.release import pump_duration_s, release_intervals
from planner.resample import resample
from planner.result import PlanResult, SolverFigures
from planner.scenario import Nodes, PumpRelease, Scenario
from planner.verify import Flights, verify

COARSE_NODES = Nodes(approach=16, release=4, recovery=16)
"""Mesh of the heading sweep: coarse, but it ranks the basins as the full mesh does."""

ACCEPTED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def shape_for(scenario: Scenario, nodes: Nodes, heading_free: bool) -> ProblemShape:
    release = scenario.payload.release
    return ProblemShape(
        release_model=release.model,
        approach=nodes.approach,
        release=release_intervals(release, nodes.release),
        recovery=nodes.recovery,
        heading_free=heading_free,
    )


def scenario_values(scenario: Scenario, heading_xy: tuple[float, float] | None = None,
                    window_deg: tuple[float, float] | None = None,
                    start_state: tuple[float, ...] | None = None) -> dict[str, float]:
    """The parameter values of the compiled problem for one scenario."""
    v, p, s = scenario.vehicle, scenario.payload, scenario.start
    we, wn = wind_velocity(scenario.environment.wind)
    ge, gn = terrain_gradient(scenario.environment.terrain)
    values = {
        "m_uav": v.mass_kg, "m_pyld": p.mass_kg, "f_usable": v.usable_thrust_n,
        "k_drag": v.drag_k_kg_per_m, "k_theta": v.pitch_gain_per_s,
        "wind_e": we, "wind_n": wn, "grad_e": ge, "grad_n": gn,
        "px0": -s.distance_m, "vx0": s.speed_mps, "pz0": s.altitude_m, "vz0": 0.0,
        "theta0": 0.0, "theta0_is_equilibrium": 1.0,
        "h_min": scenario.constraints.min_clearance_m,
        "w_t": scenario.weights.time, "w_pz": scenario.weights.release_altitude,
        "w_vx": scenario.weights.release_speed,
        "aim_centroid": 1.0 if p.release.aim == "centroid" else 0.0,
    }
    release = p.release
    if release.model == "pump":
        values["flow"] = release.flow_kg_per_s
    if release.model == "bucket":
        values.update(hole_area=release.hole_area_m2, base_area=release.base_area_m2,
                      rho_f=release.fluid_density_kg_per_m3)
    if start_state is not None:
        px, vx, pz, vz, theta = start_state
        values.update(px0=px, vx0=vx, pz0=pz, vz0=vz, theta0=theta, theta0_is_equilibrium=0.0)
    if heading_xy is not None:
        values["heading_e"], values["heading_n"] = heading_xy
    if window_deg is not None:
        values.update(window_parameters(*window_deg))
    return values


@dataclass
class _Attempt:
    raw: RawSolution
    heading_xy: tuple[float, float] | None


class Planner:
    """Plans drops; holds the compiled problems (build once, solve many times).

    Parameters
    ----------
    ipopt
        Extra IPOPT options for every compiled problem.
    """

    def __init__(self, ipopt: dict[str, Any] | None = None) -> None:
        self._ipopt = ipopt or {}
        self._problems: dict[ProblemShape, DropProblem] = {}
        self._flights = Flights()

    # -- compiled problems ----------------------------------------------------

    def problem(self, shape: ProblemShape) -> DropProblem:
        if shape not in self._problems:
            self._problems[shape] = DropProblem(shape, self._ipopt)
        return self._problems[shape]

    @property
    def build_s(self) -> float:
        """Seconds spent building the problems compiled so far."""
        return sum(p.build_s for p in self._problems.values())

    def warm_up(self, nodes: Nodes | None = None) -> float:
        """Build every problem the default requests need; returns the seconds it took."""
        nodes = nodes or Nodes()
        started = time.perf_counter()
        for model in ("immediate", "pump", "bucket"):
            scenario = Scenario.from_dict({"payload": {"mass_kg": 1.0, "release": {"model": model}}})
            for free in (False, True):
                self.problem(shape_for(scenario, nodes, free))
            self.problem(shape_for(scenario, COARSE_NODES, False))
        return time.perf_counter() - started

    # -- planning ---------------------------------------------------------------

    def plan(self, request: Mapping[str, Any] | Scenario, max_wall_s: float = 5.0) -> PlanResult:
        """Plan the drop of ``request`` (a ``schemas.PlanRequest`` dumped, or a Scenario).

        Raises
        ------
        ScenarioError
            When the request is malformed or the physics rules it out before solving.
        """
        started = time.perf_counter()
        if isinstance(request, Scenario):
            scenario, target = request, None
        else:
            scenario, target = Scenario.from_dict(request), request.get("target")
        # The plan carries the request in full, defaults filled in.
        request_dict = {**_scenario_request(scenario), "target": target}
        check_scenario(scenario)
        deadline = started + max_wall_s
        figures = SolverFigures()
        attempts = self._search(scenario, figures, deadline)
        return self._finish(scenario, request_dict, attempts, figures, started)

    def _search(self, scenario: Scenario, figures: SolverFigures, deadline: float) -> list[_Attempt]:
        c = scenario.constraints
        sector = c.heading_sector_deg
        if sector is not None and (sector[1] - sector[0]) % 360.0 == 0.0:
            c = replace(c, heading_deg=sector[0], heading_sector_deg=None)
            scenario = replace(scenario, constraints=c)
        if c.heading_deg is not None:
            heading = unit_vector(c.heading_deg)
            figures.headings_tried_deg.append(c.heading_deg)
            return [self._solve_fixed(scenario, heading, figures)]

        # Coarse sweep with continuation around the circle or across the sector.
        coarse = self.problem(shape_for(scenario, COARSE_NODES, False))
        headings = [h for h in sweep_headings(sector) if heading_problem(scenario, h) is None]
        costs: list[float | None] = []
        solutions: list[RawSolution | None] = []
        previous: RawSolution | None = None
        for h in headings:
            if time.perf_counter() > deadline:
                costs.append(None)
                solutions.append(None)
                continue
            values = scenario_values(scenario, heading_xy=unit_vector(h))
            guesses = [previous.w] if previous is not None else []
            guesses.append(envelope_guess(coarse, values, unit_vector(h)))
            raw = self._first_success(coarse, values, guesses, figures, _fixed_tau(scenario))
            figures.headings_tried_deg.append(h)
            ok = raw.return_status in ACCEPTED
            costs.append(raw.cost if ok else None)
            solutions.append(raw if ok else None)
            previous = raw if ok else previous
        candidates = local_minima(headings, costs, circular=sector is None)
        if not candidates:
            # Nothing solved on the coarse mesh: try the full mesh along the best guess.
            heading = unit_vector(headings[0]) if headings else (0.0, 1.0)
            return [self._solve_fixed(scenario, heading, figures)]

        free = self.problem(shape_for(scenario, scenario.nodes, True))
        attempts = []
        for i in candidates:
            if time.perf_counter() > deadline and attempts:
                break
            centre = headings[i]
            lo, hi = window(centre, sector)
            values = scenario_values(scenario, window_deg=(lo, hi))
            guesses = [resample(solutions[i].parts, coarse.shape, free, unit_vector(centre)),
                       envelope_guess(free, values, unit_vector(centre))]
            raw = self._first_success(free, values, guesses, figures, _fixed_tau(scenario))
            attempts.append(_Attempt(raw, None))
        return attempts

    def _solve_fixed(self, scenario: Scenario, heading: tuple[float, float],
                     figures: SolverFigures) -> _Attempt:
        problem = self.problem(shape_for(scenario, scenario.nodes, False))
        values = scenario_values(scenario, heading_xy=heading)
        guesses = [envelope_guess(problem, values, heading)]
        coarse = self.problem(shape_for(scenario, COARSE_NODES, False))
        raw = self._first_success(problem, values, guesses, figures, _fixed_tau(scenario))
        if raw.return_status not in ACCEPTED:
            # Second chance: solve the coarse mesh first and start from it.
            c_raw = self._first_success(coarse, values, [envelope_guess(coarse, values, heading)],
                                        figures, _fixed_tau(scenario))
            if c_raw.return_status in ACCEPTED:
                raw = self._first_success(problem, values,
                                          [resample(c_raw.parts, coarse.shape, problem)],
                                          figures, _fixed_tau(scenario))
        return _Attempt(raw, heading)

    def _first_success(self, problem: DropProblem, values, guesses, figures: SolverFigures,
                       fixed_tau) -> RawSolution:
        raw = None
        for guess in guesses:
            raw = problem.solve(values, guess, fixed_tau=fixed_tau)
            figures.solves += 1
            figures.iterations += raw.iterations
            if raw.return_status in ACCEPTED:
                break
        return raw

    def _finish(self, scenario: Scenario, request: dict, attempts: list[_Attempt],
                figures: SolverFigures, started: float) -> PlanResult:
        envelope = vehicle_envelope(scenario.vehicle, scenario.payload.mass_kg)
        good = [a for a in attempts if a.raw.return_status in ACCEPTED]
        sector = scenario.constraints.heading_sector_deg
        result = PlanResult(status="solver_failed", request=request, scenario=scenario,
                            envelope=envelope, solver=figures)
        if good:
            best = min(good, key=lambda a: a.raw.cost)
            plan = Manoeuvre.from_solution(scenario, best.raw, best.heading_xy)
            figures.return_status = best.raw.return_status
            if not in_sector(plan.heading_deg, sector, slack_deg=0.5):
                result.reason = f"the best heading {plan.heading_deg:.1f} deg left the sector"
            else:
                result.status = "optimal"
                result.manoeuvre = plan
                result.verification = verify(plan, self._flights)
                result.footprint = planned_footprint(plan)
        else:
            worst = min(attempts, key=lambda a: max(a.raw.violations.values()))
            figures.return_status = worst.raw.return_status
            result.status, result.reason = explain_failure(scenario, worst.raw.return_status,
                                                           worst.raw.violations)
        figures.wall_ms = (time.perf_counter() - started) * 1e3
        return result


def _fixed_tau(scenario: Scenario) -> dict[str, float] | None:
    """The pump's release stage lasts m_pyld / flow (eq. 9): its duration is not free."""
    release = scenario.payload.release
    if isinstance(release, PumpRelease):
        return {"release": pump_duration_s(scenario.payload.mass_kg, release)}
    return None


def _scenario_request(scenario: Scenario) -> dict[str, Any]:
    """The request of a scenario with every default filled in (as ``schemas.PlanRequest``)."""
    out = asdict(scenario)
    sector = out["constraints"]["heading_sector_deg"]
    if sector is not None:
        out["constraints"]["heading_sector_deg"] = {"min_deg": sector[0], "max_deg": sector[1]}
    release = out["payload"]["release"]
    if release["model"] == "immediate":
        release.pop("aim", None)
    out["target"] = None
    return out
