"""The Monte Carlo of a plan (``planner.risk``) as Ray tasks: chunks of samples, merged.

The samples are drawn here, all at once, from the seed, exactly as the local
run draws them (:func:`planner.risk.montecarlo.draw_samples`); each chunk of
them is flown open and closed loop by one Ray task; the chunks' outcomes are
joined in sample order. A sample flies alone as it flies among the others
(``planner.risk.draws``), so the result is the local run's, figure for figure:
only where the flying happens changes. Studies of thousands of samples per plan,
or of many plans, then use every core of the cluster.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from planner.report.manoeuvre import Manoeuvre
from planner.risk.assess import risk_dict
from planner.risk.draws import Draws
from planner.risk.montecarlo import (
    MonteCarlo,
    Outcomes,
    closed_loop_outcomes,
    draw_samples,
    nominal_tracking,
    open_loop_outcomes,
)
from planner.risk.uncertainty import Uncertainty
from planner.sim.mass import release_law
from planner.sim.tracker import TrackerWeights
from server.pool.ray_pool import import_ray

CHUNK_SAMPLES = 250
"""Samples per Ray task: about 0.1 s of flying, long enough to outweigh a task's overhead."""


def fly_chunk(
    plan: Manoeuvre, draws: Draws, uncertainty: Uncertainty, weights: TrackerWeights
) -> tuple[Outcomes, Outcomes, Outcomes]:
    """One chunk's (open loop, closed loop on the predicted impact, closed loop on the clock)."""
    open_loop = open_loop_outcomes(plan, draws, uncertainty)
    impact, clock = closed_loop_outcomes(plan, draws, uncertainty, nominal_tracking(plan, weights))
    return open_loop, impact, clock


def merge(parts: list[Outcomes]) -> Outcomes:
    """The chunks' outcomes as one run's: per-sample arrays joined in sample order."""
    first = parts[0]

    def joined(name: str, axis: int = 0) -> np.ndarray:
        return np.concatenate([getattr(part, name) for part in parts], axis=axis)

    return Outcomes(
        trigger=first.trigger,
        along=joined("along"),
        across=joined("across"),
        centroid_along=joined("centroid_along"),
        centroid_across=joined("centroid_across"),
        min_clearance=joined("min_clearance"),
        stuck_crash=joined("stuck_crash"),
        clearance_times=first.clearance_times,
        clearance=joined("clearance", axis=1),
    )


def monte_carlo_on_ray(
    plan: Manoeuvre,
    uncertainty: Uncertainty,
    samples: int = 500,
    seed: int = 1,
    weights: TrackerWeights | None = None,
    chunk_samples: int = CHUNK_SAMPLES,
) -> MonteCarlo:
    """:func:`planner.risk.montecarlo.monte_carlo` (closed loop on) flown in chunks of
    ``chunk_samples`` as Ray tasks on the connected cluster (``ray.init`` first)."""
    if samples < 2 or chunk_samples < 1:
        raise ValueError(
            f"samples must be at least 2 (got {samples}) and chunk_samples at least 1 "
            f"(got {chunk_samples})"
        )
    ray = import_ray()
    weights = weights or TrackerWeights()
    draws = draw_samples(plan, uncertainty, samples, np.random.default_rng(seed))
    task = ray.remote(num_cpus=1)(fly_chunk)
    # One copy of the plan in the object store for every chunk, not one per task.
    plan_ref = ray.put(plan)
    refs = [
        task.remote(plan_ref, draws.take(slice(start, start + chunk_samples)), uncertainty, weights)
        for start in range(0, samples, chunk_samples)
    ]
    chunks: list[Any] = ray.get(refs)
    return MonteCarlo(
        uncertainty=uncertainty,
        samples=samples,
        seed=seed,
        min_clearance_m=plan.scenario.constraints.min_clearance_m,
        gradual=release_law(plan).gradual,
        open_loop=merge([chunk[0] for chunk in chunks]),
        closed_loop=merge([chunk[1] for chunk in chunks]),
        closed_loop_time_trigger=merge([chunk[2] for chunk in chunks]),
    )


def assess_on_ray(
    plan: Manoeuvre,
    uncertainty: Uncertainty | None = None,
    samples: int = 500,
    seed: int = 1,
    chunk_samples: int = CHUNK_SAMPLES,
) -> dict[str, Any]:
    """The risk figures of :func:`planner.risk.assess.assess` (no sample flights), on Ray."""
    result = monte_carlo_on_ray(
        plan, uncertainty or Uncertainty(), samples, seed, None, chunk_samples
    )
    return risk_dict(result)
