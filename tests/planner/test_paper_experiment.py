"""Section V: 3.020 kg + 0.850 kg, 51 N at 80 %, no wind, flat ground, heading fixed at 0."""

import math

import pytest
from planning_model import PAPER_TRUTH, PAPER_VEHICLE

from planner import envelope_figures
from schemas import Plan

G = 9.80665
EXPERIMENT = {
    "vehicle": {
        "mass_kg": 3.02,
        "max_thrust_n": 51.0,
        "usable_thrust_fraction": 0.8,
        **PAPER_VEHICLE,
    },
    "payload": {"mass_kg": 0.85, "release": {"model": "immediate"}},
    "constraints": {"heading_deg": 0.0, "min_clearance_m": 3.0},
    "truth_model": PAPER_TRUTH,
}
"""The paper's experiment in the paper's own planning model (eq. 13), re-flown in it: the
paper's figures are its model's (with eq. 2, and flown in the truth model, see
bench/README.md)."""


@pytest.fixture(scope="module")
def default_weights(planner):
    return Plan.model_validate(planner.plan(EXPERIMENT).to_dict())


@pytest.fixture(scope="module")
def paper_weights(planner):
    # The paper does not publish its weights. Not penalising the release altitude
    # (w_pz = 0) reproduces its measured release: 12.4 m high, 11.8 m out.
    request = {
        **EXPERIMENT,
        "weights": {"time": 1.0, "release_altitude": 0.0, "release_speed": 1.0},
    }
    return Plan.model_validate(planner.plan(request).to_dict())


def _loaded():
    return envelope_figures(3.87, 40.8, 0.17)


def test_default_weights_fly_beyond_the_conventional_envelope(default_weights):
    plan = default_weights
    assert plan.status == "optimal"
    assert plan.heading_deg == pytest.approx(0.0, abs=1e-6)
    figures = _loaded()
    assert figures.v_nd_mps < plan.peak_horizontal_speed_mps <= figures.v_max_mps
    assert plan.speed_gain == pytest.approx(plan.peak_horizontal_speed_mps / figures.v_nd_mps)
    assert plan.release.position_m[2] < 25.0  # released below the start altitude
    assert plan.verification.min_clearance_m >= 3.0 - 0.05


def test_paper_weights_reach_between_one_and_a_half_v_nd_and_v_max(paper_weights):
    plan = paper_weights
    figures = _loaded()
    assert 1.5 * figures.v_nd_mps <= plan.peak_horizontal_speed_mps <= figures.v_max_mps
    assert plan.release.position_m[2] < 25.0
    assert plan.verification.min_clearance_m >= 3.0 - 0.05
    # The paper measured the average release at 12.43 m high and 11.8 m from the target.
    assert plan.release.height_above_terrain_m == pytest.approx(12.43, abs=2.0)
    assert plan.release.horizontal_distance_m == pytest.approx(11.8, abs=2.0)


@pytest.mark.parametrize("which", ["default_weights", "paper_weights"])
def test_release_failure_crashes_like_the_seventh_test(which, request):
    plan = request.getfixturevalue(which)
    failure = plan.verification.release_failure
    assert plan.verification.survives_release_failure is False
    assert failure.hits_terrain is True
    impact = failure.impact_m
    assert impact is not None and failure.impact_time_s > plan.release.time_s
    assert impact[2] == pytest.approx(0.0, abs=1e-6)  # on the flat terrain
    assert failure.impact_speed_mps > 1.0
    # The stuck path starts at the entry point and ends at the impact.
    assert failure.path_m[0] == pytest.approx(plan.entry.position_m, abs=1e-6)
    assert failure.path_m[-1] == pytest.approx(impact, abs=1e-6)
    # With the payload released, the same vehicle keeps its clearance.
    assert plan.verification.min_clearance_m >= 2.95


def test_release_hits_the_target(default_weights):
    plan = default_weights
    x, y, z = plan.release.position_m
    ve, vn, vz = plan.release.velocity_mps
    t = plan.release.fall_time_s
    # Ideal ballistics from the release state reach the target at the origin.
    assert x + ve * t == pytest.approx(0.0, abs=1e-3)
    assert y + vn * t == pytest.approx(0.0, abs=1e-3)
    assert z + vz * t - 0.5 * G * t * t == pytest.approx(0.0, abs=1e-3)
    assert plan.verification.miss_distance_m < 0.5
    assert plan.release.horizontal_distance_m == pytest.approx(math.hypot(x, y))


def test_stages_join_and_the_run_ends_climbing_past_the_target(default_weights):
    plan = default_weights
    names = [s.name for s in plan.stages]
    assert names == ["approach", "recovery"]  # the immediate model has no release stage
    assert plan.stages[0].end_s == pytest.approx(plan.stages[1].start_s)
    assert plan.stages[0].end_s == pytest.approx(plan.release.time_s)
    last = plan.trajectory[-1]
    assert last.t_s == pytest.approx(plan.stages[-1].end_s)
    assert last.position_m[1] >= 0.0  # past the target (heading north)
    assert last.velocity_mps[1] >= 0.0 and last.velocity_mps[2] >= -1e-6
    masses = {round(s.mass_kg, 6) for s in plan.trajectory}
    assert masses == {3.87, 3.02}
