"""The closed loop that re-plans (planner/replan/closed_loop.py): nominal without
uncertainty, the same draws as the tracker alone, the frames, and the plan's figures."""

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from planning_model import PLANNING_TRUTH

import schemas
from planner.replan.closed_loop import by_trigger, enu_state, replanning_monte_carlo
from planner.replan.previous import state_in_plane
from planner.risk import Uncertainty, monte_carlo
from planner.risk.simulate import Flights
from planner.sim.payload_flight import Release

PAPER_REQUEST = {"payload": {"mass_kg": 0.85}, "constraints": {"heading_deg": 0.0}}


def test_without_uncertainty_every_re_plan_keeps_the_drop_on_target(planner):
    # Flown in the plan's own model (no truth-model gap): re-planned from the exact state,
    # every flight is the plan's.
    result = planner.plan({**PAPER_REQUEST, "truth_model": PLANNING_TRUTH, "risk": {"samples": 0}})
    run = replanning_monte_carlo(
        planner, result, Uncertainty.none(), samples=2, seed=1, rate_hz=1.0
    )
    assert run.replans >= 2 * 2 and run.failed_replans == 0  # t_rel ~3.8 s: 3 re-plans each
    verification = result.verification
    for outcomes in (run.replanning, run.replanning_time_trigger):
        assert np.abs(outcomes.along).max() < 0.05
        assert np.abs(outcomes.across).max() < 1e-6
        # Re-planned from the exact state, the flight is the plan's own: on its bound (to the
        # centimetres of the re-plans' Hermite reference on the flight's grid, which the
        # tracker follows at the plan's full thrust, and the pull-out's level-off after t_f).
        assert np.abs(outcomes.min_clearance - verification.min_clearance_m).max() < 0.08


def test_the_tracker_alone_flies_the_very_draws_of_the_plain_monte_carlo(planner, paper_result):
    u = Uncertainty()
    run = replanning_monte_carlo(planner, paper_result, u, samples=4, seed=9, rate_hz=1.0)
    plain = monte_carlo(paper_result.manoeuvre, u, samples=4, seed=9)
    assert np.array_equal(run.tracker_only.along, plain.closed_loop.along)
    assert np.array_equal(run.tracker_only.min_clearance, plain.closed_loop.min_clearance)
    # Re-planning changed the flights (it is not the tracker alone under another name).
    assert not np.array_equal(run.replanning.along, plain.closed_loop.along)
    assert run.replans > 0


@settings(max_examples=60)
@given(
    measured=st.lists(st.floats(-200.0, 200.0), min_size=6, max_size=6),
    pitch=st.floats(-1.5, 1.5),
    bearing=st.floats(0.0, 2 * np.pi),
)
def test_the_estimate_goes_to_enu_and_back_to_the_plane(measured, pitch, bearing):
    heading = (np.sin(bearing), np.cos(bearing))  # east, north
    state = enu_state(np.array(measured), pitch, heading).state
    schemas.VehicleState.model_validate(
        {
            **dataclasses.asdict(state),
            "position_m": list(state.position_m),
            "velocity_mps": list(state.velocity_mps),
        }
    )
    px, vx, pz, vz, _, _ = measured
    assert state_in_plane(state, heading) == pytest.approx((px, vx, pz, vz, pitch), abs=1e-9)


def test_joined_columns_are_all_clocks_then_impacts_then_stuck():
    def part(sample: int) -> Flights:
        values = np.array([10.0 * sample, 10.0 * sample + 1, 10.0 * sample + 2])
        return Flights(
            release=Release(*(values for _ in range(6))),
            release_time=values,
            min_clearance=values,
            centroid_along=values,
            centroid_across=values,
            stuck_crash=values > 0,
            clearance=np.vstack([values, values + 0.5]),
        )

    joined = by_trigger([part(0), part(1), part(2)])
    assert joined.release_time.tolist() == [0, 10, 20, 1, 11, 21, 2, 12, 22]
    assert joined.clearance[1].tolist() == [0.5, 10.5, 20.5, 1.5, 11.5, 21.5, 2.5, 12.5, 22.5]
    assert joined.release.p_y.tolist() == joined.release_time.tolist()


def test_a_plan_asking_for_it_carries_it_and_a_short_deadline_says_why_not(planner):
    risk = {"samples": 20, "seed": 2, "replan_hz": 1.0, "replan_samples": 3}
    result = planner.plan({**PAPER_REQUEST, "risk": risk}, max_wall_s=60.0)
    plan = result.to_dict()
    schemas.Plan.model_validate(plan)
    block = plan["risk"]["closed_loop_replanning"]
    assert (block["samples"], block["replan_hz"]) == (3, 1.0)
    # Once a second until the trigger arms (t_rel ~3.9 s, armed ~0.5 s before): 3 each,
    # a 4th where a re-plan moved the release later.
    assert 3 * 3 <= block["replans"] + block["failed_replans"] <= 3 * 4
    # 9 re-plans and 3 samples are estimated at 1.35 s (REPLAN_COST_S, SAMPLE_COST_S): a
    # 1.5 s deadline held them on a quiet machine once the plan took under 0.15 s.
    rushed = planner.plan({**PAPER_REQUEST, "risk": risk}, max_wall_s=1.0).to_dict()
    parts = {o["part"]: o["reason"] for o in rushed["omitted"]}
    assert "closed_loop_replanning" not in (rushed.get("risk") or {})
    # Either it did not fit, or the plain Monte Carlo it belongs to did not: said either way.
    assert "not flown" in parts["risk.closed_loop_replanning"]


def test_the_request_refuses_a_rate_above_the_limit():
    with pytest.raises(Exception) as refused:
        schemas.PlanRequest.model_validate({**PAPER_REQUEST, "risk": {"replan_hz": 50.0}})
    assert "risk" in str(refused.value) and "10" in str(refused.value)
