"""The plan as the contract of ``schemas.Plan`` describes it, built from planner objects."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, TypedDict

import schemas
from planner.model.ballistics import landing_point
from planner.model.envelope import Envelope
from planner.model.environment import terrain_gradient
from planner.model.fire_zone import zone_of
from planner.model.scenario import Scenario
from planner.ocp.layout import RawSolution
from planner.report.abort_gate import abort_gate_dict
from planner.report.conventional import conventional_dict, exposure_ratio
from planner.report.exposure import exposure
from planner.report.footprint import Footprint, on_terrain
from planner.report.manoeuvre import Manoeuvre
from planner.report.site import site_dict, start_conversion
from planner.report.trajectory import DEFAULT_DT_S, peak_horizontal_speed, sample
from planner.report.verify import Verification


@dataclass
class SolverFigures:
    """What the NLP solves of one plan cost: solves, iterations, wall time, headings tried."""

    iterations: int = 0
    wall_ms: float = 0.0
    solves: int = 0
    return_status: str = "not run"
    warm_started: bool = False
    headings_tried_deg: list[float] = field(default_factory=list)

    def count(self, raw) -> None:
        """Add one NLP solve (a ``RawSolution``) to the totals."""
        self.solves += 1
        self.iterations += raw.iterations

    def absorb(self, other: SolverFigures) -> None:
        """Add the solves and headings of ``other`` (part of the same plan)."""
        self.solves += other.solves
        self.iterations += other.iterations
        self.headings_tried_deg += other.headings_tried_deg


class Omitted(TypedDict):
    """One ``schemas.Omission``: its ``part`` is one the schema lists."""

    part: schemas.OmittedPart
    reason: str


@dataclass
class PlanResult:
    """One planned drop: the status, and when optimal the manoeuvre and its checks."""

    status: schemas.PlanStatus
    request: dict[str, Any]
    scenario: Scenario
    envelope: Envelope
    solver: SolverFigures
    reason: str | None = None
    manoeuvre: Manoeuvre | None = None
    verification: Verification | None = None
    footprint: Footprint | None = None
    raw: RawSolution | None = None
    replanned_from: str | None = None
    dt_s: float = DEFAULT_DT_S
    risk: dict[str, Any] | None = None
    """The Monte Carlo figures of :func:`planner.risk.assess` (``schemas.Risk``), when asked."""
    safety: dict[str, Any] | None = None
    """The rounds of a risk-bounded plan (:mod:`planner.safety.risk_bound`), when asked."""
    conventional: PlanResult | None = None
    """The conventional drop of the same scenario (:mod:`planner.safety.conventional`)."""
    omitted: list[Omitted] = field(default_factory=list)
    """What the request asked and the plan left out, each ``{"part", "reason"}``
    (``schemas.Omission``): work the deadline left no time for, or that failed."""

    def to_dict(self, dt_s: float | None = None) -> dict[str, Any]:
        """The plan as a JSON-ready dict that validates as ``schemas.Plan``.

        ``dt_s`` overrides the sampling step of the trajectory.
        """
        dt_s = dt_s or self.dt_s
        out: dict[str, Any] = {
            "id": None,
            "created_at": None,
            "replanned_from": self.replanned_from,
            "status": self.status,
            "reason": self.reason,
            "request": self.request,
            "envelope": self.envelope.to_dict(),
            "solver": solver_dict(self.solver),
            "dt_s": dt_s,
            "stages": [],
            "trajectory": [],
            "failsafe_trajectory": None,
            "omitted": self._omitted(),
        }
        conversion = start_conversion(self.scenario)
        if conversion is not None:
            out["start_conversion"] = conversion
        if self.safety is not None:  # a risk-bounded plan's rounds, met or not
            out["safety"] = self.safety
        plan = self.manoeuvre
        if plan is None:
            return finite(out)
        out.update(_manoeuvre_dict(plan, self.scenario, self.envelope, dt_s))
        if plan.failsafe is not None:  # the stuck-payload branch, sampled as the plan is
            out["failsafe_trajectory"] = sample(plan.failsafe, dt_s)
        if self.raw is not None:
            out["solution"] = _solution_dict(self.raw)
        if self.footprint is not None:
            out["footprint"] = _footprint_dict(plan, self.footprint)
        if self.verification is not None:
            out["verification"] = _verification_dict(plan, self.verification)
            if self.scenario.airspace is not None:
                out["obstacles"] = list(self.verification.obstacles)
        if self.risk is not None:
            out["risk"] = self.risk
        out.update(self._exposure_dict(out["trajectory"], dt_s))
        site = site_dict(plan)
        if site is not None:
            out["site"] = site
        return finite(out)

    def _omitted(self) -> list[Omitted]:
        """This plan's omissions, then its conventional drop's (``conventional.<part>``)."""
        out = [Omitted(part=o["part"], reason=o["reason"]) for o in self.omitted]
        if self.conventional is not None:
            for o in self.conventional.omitted:
                part = schemas.conventional_part(o["part"])
                if part is not None:
                    out.append(Omitted(part=part, reason=o["reason"]))
        return out

    def _exposure_dict(self, samples: list[dict], dt_s: float) -> dict[str, Any]:
        """``exposure`` of the sampled trajectory, and the ``conventional`` drop with the
        ``exposure_ratio`` (its time in zone over this plan's) when it was planned."""
        zone = zone_of(self.scenario)
        gradient = terrain_gradient(self.scenario.environment.terrain)
        site = self.scenario.site
        ground = None if site is None else site.enu_ground
        figures = exposure(samples, gradient, zone, ground)
        out: dict[str, Any] = {"exposure": figures.to_dict()}
        if self.conventional is not None:
            with_samples = self.scenario.conventional.trajectory
            other = self.conventional.to_dict(dt_s)
            out["conventional"] = conventional_dict(other, gradient, zone, with_samples, ground)
            out["exposure_ratio"] = exposure_ratio(figures, out["conventional"])
        return out


def solver_dict(s: SolverFigures) -> dict[str, Any]:
    return {
        "iterations": s.iterations,
        "wall_ms": s.wall_ms,
        "solves": s.solves,
        "return_status": s.return_status,
        "warm_started": s.warm_started,
        "headings_tried_deg": s.headings_tried_deg,
    }


def _manoeuvre_dict(
    plan: Manoeuvre, scenario: Scenario, envelope: Envelope, dt_s: float
) -> dict[str, Any]:
    """Heading, cost terms (eq. 15), entry, release, stages and the sampled trajectory."""
    samples = sample(plan, dt_s)
    x_rel = plan.states[plan.release_node]
    w = scenario.weights
    peak = peak_horizontal_speed(plan, samples)
    v_nd = envelope.loaded.v_nd_mps
    return {
        "heading_deg": plan.heading_deg,
        "cost": {
            "total": plan.cost,
            "time": w.time * plan.final_time,
            "release_altitude": w.release_altitude * float(x_rel[2]),
            "release_speed": -w.release_speed * float(x_rel[1]),
        },
        "entry": {
            "position_m": plan.to_enu(plan.states[0, 0], plan.states[0, 2]),
            "velocity_mps": plan.velocity_enu(plan.states[0, 1], plan.states[0, 3]),
            "pitch_rad": float(plan.states[0, 4]),
        },
        "release": release_dict(plan, scenario),
        "abort_gate": abort_gate_dict(plan),
        "stages": [
            {"name": name, "start_s": t0, "end_s": t1, "intervals": count}
            for name, t0, t1, count in plan.stage_bounds()
        ],
        "trajectory": samples,
        "peak_horizontal_speed_mps": peak,
        "speed_gain": peak / v_nd if v_nd else None,
    }


def release_dict(plan: Manoeuvre, scenario: Scenario) -> dict[str, Any]:
    """The release point in ENU, its height above the terrain and the payload's fall time."""
    x_rel = plan.states[plan.release_node]
    rel_pos = plan.to_enu(x_rel[0], x_rel[2])
    rel_vel = plan.velocity_enu(x_rel[1], x_rel[3])
    gradient = terrain_gradient(scenario.environment.terrain)
    _, fall_time = landing_point(rel_pos, rel_vel, gradient)
    if scenario.site is not None:  # the arc meets the DEM at the target, after t_ff of G
        fall_time = plan.fall_time
    return {
        "time_s": plan.release_time,
        "position_m": [float(v) for v in rel_pos],
        "velocity_mps": [float(v) for v in rel_vel],
        "height_above_terrain_m": float(x_rel[2] - plan.ground.exact_m(x_rel[0])),
        "horizontal_distance_m": float(abs(x_rel[0])),
        "fall_time_s": float(fall_time),
        "end_time_s": plan.release_end_time,
    }


def _solution_dict(raw: RawSolution) -> dict[str, Any]:
    """The NLP's solution and multipliers: what a warm re-plan starts from."""
    shape = raw.shape
    return {
        "release_model": shape.release_model,
        "approach": shape.approach,
        "release": shape.release,
        "recovery": shape.recovery,
        "heading_free": shape.heading_free,
        "failsafe": shape.failsafe,
        "keep_out": shape.keep_out,
        "w": raw.w.tolist(),
        "lam_w": raw.lam_w.tolist(),
        "lam_g": raw.lam_g.tolist(),
    }


def _footprint_dict(plan: Manoeuvre, f: Footprint) -> dict[str, Any]:
    return {
        "aim": f.aim,
        "first_m": on_terrain(plan, f.first_px),
        "last_m": on_terrain(plan, f.last_px),
        "centroid_m": on_terrain(plan, f.centroid_px),
        "spread_m": f.spread_m,
        "length_m": f.length_m,
        "parcels_m": [on_terrain(plan, x) for x in f.parcels_px],
    }


def _verification_dict(plan: Manoeuvre, v: Verification) -> dict[str, Any]:
    """The re-flight's figures in ENU, with the stuck-payload branch."""
    failure_path = [plan.to_enu(px, pz) for px, pz in v.failure_path]
    return {
        "integrator": v.integrator,
        "impact_m": on_terrain(plan, v.impact_px),
        "miss_distance_m": v.miss_distance_m,
        "centroid_miss_m": v.centroid_miss_m,
        "min_clearance_m": v.min_clearance_m,
        "min_clearance_position_m": plan.to_enu(*v.min_clearance_px_pz),
        "min_clearance_time_s": v.min_clearance_time_s,
        "peak_speed_mps": v.peak_speed_mps,
        "max_state_error_m": v.max_state_error_m,
        "survives_release_failure": not v.failure_hits_terrain,
        "release_failure": {
            "hits_terrain": v.failure_hits_terrain,
            "impact_m": (plan.to_enu(*v.failure_impact_px_pz) if v.failure_impact_px_pz else None),
            "impact_time_s": v.failure_impact_time_s,
            "impact_speed_mps": v.failure_impact_speed_mps,
            "min_clearance_m": v.failure_min_clearance_m,
            "path_m": failure_path,
        },
    }


def finite(value: Any) -> Any:
    """Plain floats throughout; NaN or inf would break JSON and the contract."""
    # A plan holds about 185,000 values, most of them finite plain floats, kept without a
    # call (x - x is 0.0 for them, NaN for NaN and inf): the walk was 60 % of to_dict.
    if isinstance(value, dict):
        return {k: v if type(v) is float and v - v == 0.0 else finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [v if type(v) is float and v - v == 0.0 else finite(v) for v in value]
    if isinstance(value, float) or hasattr(value, "item"):
        number = float(value)
        if not math.isfinite(number):
            raise ValueError(f"non-finite number in the plan: {number}")
        return number
    return value
