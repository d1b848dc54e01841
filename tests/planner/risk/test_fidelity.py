"""The plan flown as a multicopter flies: the model-form gap every plan reports, a failsafe
plan's stuck flights on its branch after the detection delay, the pull-out's tail after
t_f, and one levelling thrust for the re-flight and the Monte Carlo."""

from dataclasses import replace

import numpy as np
import pytest
from planning_model import PAPER_TRUTH, PAPER_VEHICLE, in_planning_model

import schemas
from planner.compiled.flights import Flights
from planner.model.airframe import TruthModel
from planner.report.verify import levelling_thrust_n, verify
from planner.risk import Uncertainty, assess, monte_carlo
from planner.risk.assess import model_form
from planner.risk.columns import STUCK
from planner.risk.montecarlo import draw_samples
from planner.risk.simulate import fly
from planner.sim.grid import step_grid, stuck_grid
from planner.sim.mass import release_law

FAILSAFE_PAPER = {
    "payload": {"mass_kg": 0.85},
    "constraints": {"heading_deg": 0.0},
    "safety": {"failsafe": "stuck_payload"},
    "risk": {"samples": 0},
    "conventional": {"enabled": False},
    # The paper's model (eq. 13), in which its plain plan's stuck payload crashes.
    "vehicle": PAPER_VEHICLE,
    "truth_model": PAPER_TRUTH,
}


@pytest.fixture(scope="module")
def failsafe_result(planner):
    result = planner.plan(FAILSAFE_PAPER, max_wall_s=30.0)
    assert result.status == "optimal", result.reason
    return result


def test_every_plan_reports_its_model_form_gap(paper_result):
    risk = schemas.Plan.model_validate(paper_result.to_dict()).risk
    assert risk is not None and risk.model_form is not None
    gap = risk.model_form
    assert gap.truth_model == schemas.TruthModel()  # the default truth model, every setting
    assert gap.open_loop.release_trigger == "time"
    assert gap.closed_loop.release_trigger == "predicted_impact"
    # Planned with eq. 2 the truth model's gap is the motors' lag: centimetres to a metre.
    assert abs(gap.open_loop.miss_m) < 1.5 and gap.open_loop.min_clearance_m > 1.5
    # The tracker closes most of it.
    assert abs(gap.closed_loop.miss_m) <= abs(gap.open_loop.miss_m) + 0.05


def test_in_its_own_model_a_plan_has_no_model_form_gap(paper_planning_plan):
    gap = model_form(paper_planning_plan)
    h_min = paper_planning_plan.scenario.constraints.min_clearance_m
    for loop in ("open_loop", "closed_loop"):
        assert abs(gap[loop]["miss_m"]) < 0.03
        assert gap[loop]["min_clearance_m"] == pytest.approx(h_min, abs=0.03)


def test_eq_13s_plan_flown_in_eq_2_lands_long_and_high(planner):
    # The finding: the paper's plan made with eq. 13, flown with eq. 2, lands metres
    # long and passes metres above its clearance; planned with eq. 2 it does not.
    request = {
        "payload": {"mass_kg": 0.85},
        "constraints": {"heading_deg": 0.0},
        "risk": {"samples": 0},
        "conventional": {"enabled": False},
    }
    per_axis = planner.plan({**request, "vehicle": PAPER_VEHICLE}).manoeuvre
    vector = planner.plan(request).manoeuvre
    eq2_only = TruthModel("vector", 0.0, 0.0, False)
    flown = [
        replace(m, scenario=replace(m.scenario, truth_model=eq2_only)) for m in (per_axis, vector)
    ]
    gaps = [model_form(m)["open_loop"] for m in flown]
    assert gaps[0]["miss_m"] > 1.5 and gaps[0]["min_clearance_m"] > 5.0
    assert abs(gaps[1]["miss_m"]) < 0.03 and gaps[1]["min_clearance_m"] == pytest.approx(
        3.0, abs=0.05
    )


def test_a_failsafe_plans_stuck_flights_fly_its_branch(failsafe_result):
    plan = in_planning_model(failsafe_result.manoeuvre)
    branch = plan.failsafe
    # Without uncertainty (no detection delay) the stuck flight is the branch itself: its
    # path passes through the branch's nodes, not the plan's.
    grid = stuck_grid(plan, 1, 0.0)
    draws = draw_samples(plan, Uncertainty.none(), 1, np.random.default_rng(0), navigation=False)
    flown = fly(
        grid,
        release_law(plan),
        plan.states[0],
        draws,
        np.zeros(1, int),
        np.full(1, STUCK),
        record=True,
    )
    assert np.abs(flown.path[:, :5, 0] - branch.states).max() < 1e-5
    assert np.abs(flown.path[-1, :5, 0] - plan.states[-1]).max() > 1.0
    # It survives, as the re-flight of the branch does; so do the Monte Carlo's stuck flights.
    assert not verify(plan, Flights()).failure_hits_terrain
    mc = monte_carlo(plan, Uncertainty.none(), samples=2, seed=1)
    for outcomes in (mc.open_loop, mc.closed_loop, mc.closed_loop_time_trigger):
        assert not outcomes.stuck_crash.any()


def test_the_branch_is_flown_after_the_detection_delay(failsafe_result):
    plan = in_planning_model(failsafe_result.manoeuvre)
    t_rel = plan.release_time
    grid = stuck_grid(plan, 2, 0.3)
    nominal, branch = step_grid(plan, 2), step_grid(plan.failsafe, 2)
    before = grid.times[:-1] < t_rel + 0.3 - 1e-9
    # The plan's own controls until t_rel + 0.3 s, the branch's (at their planned times) after.
    index = np.searchsorted(nominal.times, grid.times[:-1][before] + 1e-9, side="right") - 1
    assert np.allclose(grid.theta_ref[before], nominal.theta_ref[index])
    late = grid.times[:-1][~before]
    index = np.searchsorted(branch.times, late + 1e-9, side="right") - 1
    assert np.allclose(grid.theta_ref[~before], branch.theta_ref[index])
    assert grid.final_time == pytest.approx(branch.final_time)
    assert np.isclose(grid.times, t_rel + 0.3).any()
    # The delay the uncertainty model sets is the one flown: the stuck flights differ.
    draws = draw_samples(plan, Uncertainty.none(), 1, np.random.default_rng(0), navigation=False)
    law, start = release_law(plan), plan.states[0]
    paths = [
        fly(
            stuck_grid(plan, 1, delay),
            law,
            start,
            draws,
            np.zeros(1, int),
            np.full(1, STUCK),
            record=True,
        )
        for delay in (0.0, 0.3)
    ]
    assert abs(paths[0].min_clearance[0] - paths[1].min_clearance[0]) > 1e-3


def test_the_detection_delay_is_the_mechanisms_latency_plus_the_detection_time():
    u = Uncertainty()
    assert u.stuck_detection_delay_s("gripper") == pytest.approx(0.02 + 0.2)
    assert u.stuck_detection_delay_s("pump") == pytest.approx(0.15 + 0.2)
    assert Uncertainty.none().stuck_detection_delay_s("gripper") == 0.0


def test_released_flights_are_followed_past_t_f_until_safe(paper_planning_plan):
    # The paper's plan cut before its pull-out ends: at the cut it is still sinking, so the
    # flights level off after it and their least clearance is in that tail, below the cut's.
    plan = paper_planning_plan
    cut = plan.shape.recovery - 3  # three intervals of the pull-out are left
    n = plan.intervals - cut
    short = replace(
        plan,
        shape=replace(plan.shape, recovery=plan.shape.recovery - cut),
        states=plan.states[: n + 1],
        controls=plan.controls[:n],
        node_times=plan.node_times[: n + 1],
        stage_names=plan.stage_names[:n],
        node_mass=plan.node_mass[: n + 1],
        interval_mass=plan.interval_mass[:n],
    )
    assert short.states[-1, 3] < -0.5  # sinking at its end
    mc = monte_carlo(short, Uncertainty.none(), samples=2, seed=1, closed_loop=False)
    rise = short.plane.rise
    at_end = short.states[-1, 2] - rise * short.states[-1, 0]
    times, band = mc.open_loop.clearance_times, mc.open_loop.clearance
    tail = times > short.final_time + 1e-9
    assert times[-1] > short.final_time + 0.3  # the band goes on after t_f
    assert band[tail].min() < at_end - 0.3
    assert (mc.open_loop.min_clearance <= band[tail].min(axis=0) + 1e-12).all()
    # The re-flight follows it the same way, to centimetres.
    checked = verify(short, Flights())
    assert checked.min_clearance_time_s > short.final_time
    assert mc.open_loop.min_clearance[0] == pytest.approx(checked.min_clearance_m, abs=0.1)


def test_the_re_flight_and_the_monte_carlo_level_off_on_the_same_thrust(planner):
    # A risk-bounded plan is solved with a reduced thrust limit; after t_f both the re-flight
    # and the Monte Carlo level off on the vehicle's whole usable thrust.
    result = planner.plan(
        {
            "payload": {"mass_kg": 0.85},
            "constraints": {"heading_deg": 0.0},
            "safety": {"max_ground_contact_probability": 0.2},
            "risk": {"samples": 0},
            "conventional": {"enabled": False},
            "vehicle": PAPER_VEHICLE,
            "truth_model": PAPER_TRUTH,
        }
    )
    plan = result.manoeuvre
    usable = plan.scenario.vehicle.usable_thrust_n
    assert levelling_thrust_n(plan.scenario) == usable
    assert step_grid(plan, 2).levelling_thrust == usable
    assert plan.usable_thrust <= usable


def test_assess_reports_the_gap_with_the_figures(paper_plan):
    figures = assess(paper_plan, Uncertainty(), samples=20, seed=3)
    assert set(figures["model_form"]) == {"truth_model", "open_loop", "closed_loop"}
    assert figures["model_form"]["truth_model"]["drag"] == "vector"
