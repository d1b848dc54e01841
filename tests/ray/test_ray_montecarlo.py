"""The Monte Carlo of a plan flown as Ray tasks gives the local run's figures, to the bit."""

from __future__ import annotations

import json

import numpy as np
import pytest

from planner import Planner
from planner.risk.assess import assess
from planner.risk.montecarlo import monte_carlo
from planner.risk.uncertainty import Uncertainty
from server.pool.ray_montecarlo import assess_on_ray, monte_carlo_on_ray

REQUEST = {
    "payload": {"mass_kg": 0.85},
    "constraints": {"heading_deg": 0.0},
    "nodes": {"approach": 12, "release": 4, "recovery": 12},
    "risk": {"samples": 0},
}


@pytest.fixture(scope="module")
def ray_session(ray_cluster):
    import ray

    ray.init(address=ray_cluster.address, namespace="firedrop-tests", log_to_driver=False)
    try:
        yield ray
    finally:
        ray.shutdown()


@pytest.fixture(scope="module")
def plan():
    result = Planner().plan(REQUEST)
    assert result.status == "optimal", result.reason
    return result.manoeuvre


def test_chunks_on_ray_give_the_local_figures_for_the_same_seed(ray_session, plan):
    uncertainty = Uncertainty(wind_speed_error_sigma_mps=1.5)
    local = assess(plan, uncertainty, samples=300, seed=11)
    # 300 samples in chunks of 64: five tasks, the last one short, across both nodes.
    remote = assess_on_ray(plan, uncertainty, samples=300, seed=11, chunk_samples=64)
    assert json.dumps(remote, sort_keys=True) == json.dumps(local, sort_keys=True)
    # And another seed does change them: the comparison can fail.
    other = assess_on_ray(plan, uncertainty, samples=300, seed=12, chunk_samples=64)
    assert other["closed_loop"]["cep50_m"] != local["closed_loop"]["cep50_m"]


def test_every_sample_lands_where_the_local_run_lands_it(ray_session, plan):
    uncertainty = Uncertainty()
    local = monte_carlo(plan, uncertainty, 130, 3)
    remote = monte_carlo_on_ray(plan, uncertainty, 130, 3, chunk_samples=50)
    for loop in ("open_loop", "closed_loop", "closed_loop_time_trigger"):
        mine, theirs = getattr(local, loop), getattr(remote, loop)
        for field in ("along", "across", "min_clearance", "stuck_crash", "clearance"):
            assert np.array_equal(getattr(mine, field), getattr(theirs, field)), (loop, field)


def test_a_bad_chunk_size_is_refused_in_words(plan):
    with pytest.raises(ValueError, match="chunk_samples at least 1"):
        monte_carlo_on_ray(plan, Uncertainty(), 100, 1, chunk_samples=0)
