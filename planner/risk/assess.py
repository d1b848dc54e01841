"""The risk of one plan as a JSON-ready dict: :func:`assess`.

``assess(plan, uncertainty, samples, seed)`` flies :func:`planner.risk.montecarlo.monte_carlo`
and reports, per loop and trigger, these figures (docs/risk.md)::

    {"release_trigger": "time" | "predicted_impact",
     "landing_along_m": {"mean", "std"}, "landing_cross_m": {"mean", "std"},
     "cep50_m", "cep90_m", "min_clearance_m": {"p01", "p05", "p50"},
     "ground_contact_probability": {"estimate", "ci95": [lo, hi]},
     "below_min_clearance_probability": {...},
     "stuck_payload_crash_probability": {...},
     "clearance_band": {"time_s", "p05_m", "p50_m"}}

plus, for a gradual release (pump, bucket), ``"centroid"``: the landing
figures of the mass-weighted centroid. Landings are of the aimed parcel
(the first one, or the centroid when the plan aims it), in metres from the
target along the heading (x_T) and across it (y_T, to the left).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from planner.report.manoeuvre import Manoeuvre
from planner.risk.figures import (
    clearance_band,
    clearance_quantiles,
    landing_figures,
    probability,
)
from planner.risk.montecarlo import MonteCarlo, Outcomes, monte_carlo, nominal_tracking
from planner.risk.sampled import sampled_flights
from planner.risk.simulate import Tracking
from planner.risk.uncertainty import Uncertainty
from planner.sim.tracker import TrackerWeights

BELOW_TOLERANCE_M = 1e-3
"""A flight is below the minimum clearance when more than 1 mm under it: the nominal
plan sits on the bound to within the solver's tolerance."""


def assess(
    plan: Any,
    uncertainty: Uncertainty | None = None,
    samples: int = 500,
    seed: int = 1,
    weights: TrackerWeights | None = None,
    sample_flights: int = 0,
) -> dict[str, Any]:
    """The risk figures of ``plan`` (a :class:`planner.report.result.PlanResult` with a
    manoeuvre, or a :class:`Manoeuvre`) under ``uncertainty`` (default: the defaults).

    Returns {"samples", "seed", "uncertainty", "open_loop", "closed_loop",
    "closed_loop_time_trigger"}: the open loop with the clock trigger, the
    closed loop with the predicted-impact trigger, and the closed loop with the clock;
    with ``sample_flights`` > 0 also "sample_flights", the first of the closed loop's
    flights as paths (:func:`planner.risk.sampled.sampled_flights`).
    """
    manoeuvre = plan if isinstance(plan, Manoeuvre) else getattr(plan, "manoeuvre", None)
    if manoeuvre is None:
        raise ValueError("a plan without a manoeuvre (not optimal) has no risk to assess")
    if samples < 2:
        raise ValueError(f"samples must be at least 2 for a dispersion, not {samples}")
    u = uncertainty or Uncertainty()
    # The tracker about the plan, built once for the three flights below (a nominal flight
    # and the LQR's Riccati sweep: a third of a default Monte Carlo's fixed cost).
    tracking = nominal_tracking(manoeuvre, weights or TrackerWeights())
    result = monte_carlo(manoeuvre, u, samples, seed, weights, tracking=tracking)
    out = risk_dict(result)
    out["model_form"] = model_form(manoeuvre, weights, tracking)
    if sample_flights > 0:
        out["sample_flights"] = sampled_flights(
            manoeuvre, u, samples, seed, sample_flights, weights, tracking
        )
    return out


def assess_scenario(plan: Any) -> dict[str, Any] | None:
    """The risk of ``plan`` (a PlanResult or a Manoeuvre) as its scenario asks
    (``scenario.risk`` and ``scenario.uncertainty``, the request's), with the time it took
    in "wall_ms"; None when it asks for no samples."""
    started = time.perf_counter()
    manoeuvre = plan if isinstance(plan, Manoeuvre) else getattr(plan, "manoeuvre", None)
    if manoeuvre is None:
        return None
    settings = manoeuvre.scenario.risk
    if settings.samples <= 0:
        return None
    uncertainty = Uncertainty.from_dict(manoeuvre.scenario.uncertainty)
    out = assess(
        manoeuvre,
        uncertainty,
        settings.samples,
        settings.seed,
        sample_flights=settings.sample_flights,
    )
    out["wall_ms"] = (time.perf_counter() - started) * 1e3
    return out


def model_form(
    plan: Manoeuvre, weights: TrackerWeights | None = None, tracking: Tracking | None = None
) -> dict[str, Any]:
    """The model-form gap of ``plan``: its nominal controls flown without uncertainty in the
    truth model (the scenario's ``truth_model``), open loop on the clock and closed loop
    (the tracker, predicted-impact trigger; ``tracking``: :func:`nominal_tracking` of
    ``plan`` and ``weights`` when the caller has it), the pull-out's tail included::

        {"truth_model": {...its settings...},
         "open_loop": {"release_trigger", "miss_m", "min_clearance_m"},
         "closed_loop": {"release_trigger", "miss_m", "min_clearance_m"}}

    ``miss_m`` is the aimed parcel's landing along the heading from the target (positive
    long), ``min_clearance_m`` the least height above the terrain (eq. 18).
    """
    nominal = monte_carlo(plan, Uncertainty.none(), 1, 0, weights, tracking=tracking)

    def gap(outcomes: Outcomes) -> dict[str, Any]:
        return {
            "release_trigger": outcomes.trigger,
            "miss_m": float(outcomes.along[0]),
            "min_clearance_m": float(outcomes.min_clearance[0]),
        }

    return {
        "truth_model": plan.scenario.truth_model.to_dict(),
        "open_loop": gap(nominal.open_loop),
        "closed_loop": gap(nominal.closed_loop),
    }


def risk_dict(result: MonteCarlo) -> dict[str, Any]:
    """The JSON-ready figures of a :class:`MonteCarlo`."""
    return {
        "samples": result.samples,
        "seed": result.seed,
        "uncertainty": result.uncertainty.to_dict(),
        "open_loop": outcome_figures(result.open_loop, result.min_clearance_m, result.gradual),
        "closed_loop": outcome_figures(result.closed_loop, result.min_clearance_m, result.gradual),
        "closed_loop_time_trigger": outcome_figures(
            result.closed_loop_time_trigger, result.min_clearance_m, result.gradual
        ),
    }


def outcome_figures(outcomes: Outcomes, min_clearance_m: float, gradual: bool) -> dict[str, Any]:
    """F of one loop and trigger (``min_clearance_m``: the plan's bound, eq. 18; ``gradual``:
    a pump or bucket release, which adds its centroid's landing)."""
    o = outcomes
    figures: dict[str, Any] = {
        "release_trigger": o.trigger,
        **landing_figures(o.along, o.across),
        "min_clearance_m": clearance_quantiles(o.min_clearance),
        "ground_contact_probability": probability(o.min_clearance < 0.0),
        "below_min_clearance_probability": probability(
            o.min_clearance < min_clearance_m - BELOW_TOLERANCE_M
        ),
        "stuck_payload_crash_probability": probability(o.stuck_crash),
        "clearance_band": clearance_band(o.clearance_times, o.clearance),
    }
    if gradual and np.isfinite(o.centroid_along).all():
        figures["centroid"] = landing_figures(o.centroid_along, o.centroid_across)
    return figures
