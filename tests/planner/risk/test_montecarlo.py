"""The Monte Carlo of the paper's experiment: nominal, seeds, the tracker, the loop baseline."""

import numpy as np
import pytest
from planning_model import in_planning_model

from planner.compiled.flights import Flights
from planner.report.verify import verify
from planner.risk import Uncertainty, assess, monte_carlo
from planner.risk.assess import model_form, risk_dict
from planner.risk.columns import STUCK, TIME
from planner.risk.draws import draw
from planner.risk.sampled import sampled_flights
from planner.risk.simulate import fly
from planner.sim.grid import step_grid
from planner.sim.mass import release_law


@pytest.fixture(scope="module")
def verification(paper_planning_plan):
    return verify(paper_planning_plan, Flights())


def test_no_uncertainty_flies_the_nominal_plan(paper_planning_plan, verification):
    result = monte_carlo(paper_planning_plan, Uncertainty.none(), samples=4, seed=1)
    for outcomes in (result.open_loop, result.closed_loop, result.closed_loop_time_trigger):
        # The plan lands its payload on the target (verify: about 1 mm).
        assert np.abs(outcomes.along).max() < 0.03
        assert np.abs(outcomes.across).max() < 1e-9
        assert np.abs(outcomes.min_clearance - verification.min_clearance_m).max() < 0.02
        # The stuck payload: the same verdict as verify's deterministic re-flight.
        assert (outcomes.stuck_crash == verification.failure_hits_terrain).all()


def test_the_truth_models_re_flight_and_monte_carlo_agree(paper_plan):
    # Both fly the truth model (eq. 2, the motors' lag, the authority and the rate limit):
    # the open loop without uncertainty lands where verify's fine re-flight lands.
    checked = verify(paper_plan, Flights())
    result = monte_carlo(paper_plan, Uncertainty.none(), samples=2, seed=1, closed_loop=False)
    assert np.abs(result.open_loop.along - checked.impact_px).max() < 0.1
    assert np.abs(result.open_loop.min_clearance - checked.min_clearance_m).max() < 0.1


def test_open_loop_flight_without_uncertainty_passes_through_the_plans_nodes(
    paper_planning_plan,
):
    plan = paper_planning_plan
    grid = step_grid(plan, 1)
    draws = draw(plan, grid, Uncertainty.none(), 1, np.random.default_rng(0))
    flown = fly(
        grid,
        release_law(plan),
        plan.states[0],
        draws,
        np.zeros(1, int),
        np.full(1, TIME),
        record=True,
    )
    assert np.abs(flown.path[:, :5, 0] - plan.states).max() < 1e-5


def test_same_seed_same_figures_different_seed_different(paper_plan):
    u = Uncertainty()
    first = assess(paper_plan, u, samples=40, seed=5)
    again = assess(paper_plan, u, samples=40, seed=5)
    other = assess(paper_plan, u, samples=40, seed=6)
    assert first == again
    assert first["closed_loop"] != other["closed_loop"]
    assert first["open_loop"]["landing_along_m"] != other["open_loop"]["landing_along_m"]


def test_the_tracker_shrinks_the_dispersion_of_the_same_samples(paper_plan):
    # Without navigation errors (the tracker's own noise) the closed loop must do
    # better than the open loop on the very same vehicles, winds and gusts.
    u = Uncertainty(
        position_noise_m=0.0, velocity_noise_mps=0.0, position_bias_m=0.0, altitude_bias_m=0.0
    )
    result = monte_carlo(paper_plan, u, samples=120, seed=2)
    open_std = result.open_loop.along.std()
    # In the truth model: the motors' lag, which the tracker's model leaves out, costs it a
    # part of its gain on the clock (0.85 of the open loop's spread in the planning model).
    assert result.closed_loop_time_trigger.along.std() < 0.95 * open_std
    assert result.closed_loop.along.std() < 0.5 * open_std
    assert (
        np.hypot(result.closed_loop.along, result.closed_loop.across).mean()
        < np.hypot(result.open_loop.along, result.open_loop.across).mean()
    )


def test_one_sample_alone_flies_as_among_the_others(paper_plan):
    # The vectorised flight is a loop over samples done at once: sample 3 flown
    # alone (the bench's loop baseline) gives the same numbers.
    grid = step_grid(paper_plan, 1)
    law = release_law(paper_plan)
    draws = draw(paper_plan, grid, Uncertainty(), 6, np.random.default_rng(9), navigation=False)
    s = np.arange(6)
    together = fly(
        grid,
        law,
        paper_plan.states[0],
        draws,
        np.r_[s, s],
        np.r_[np.full(6, TIME), np.full(6, STUCK)],
    )
    alone = fly(
        grid, law, paper_plan.states[0], draws.take(3), np.zeros(2, int), np.array([TIME, STUCK])
    )
    assert np.allclose(together.release.p_x[3], alone.release.p_x[0], rtol=0, atol=1e-12)
    assert np.allclose(together.min_clearance[[3, 9]], alone.min_clearance, rtol=0, atol=1e-12)
    assert (together.stuck_crash[[3, 9]] == alone.stuck_crash).all()


def test_a_wind_the_plan_did_not_know_moves_the_open_loop_landing_downwind(paper_plan):
    # A tailwind error alone (along the heading: north, so from the south) only.
    u = Uncertainty.none()
    tail = monte_carlo(
        paper_plan,
        Uncertainty.from_dict({**u.to_dict(), "wind_speed_error_sigma_mps": 2.0}),
        samples=60,
        seed=3,
        closed_loop=False,
    )
    # A calm plan draws the error's bearing uniformly: the landing moves with the
    # along-track component, both ways, by metres (issue 17: +4.4 / -4.8 m at 2 m/s).
    assert tail.open_loop.along.std() > 1.0
    assert tail.open_loop.across.std() > 0.1


def test_payload_drag_shortens_the_drop(paper_plan):
    plain = monte_carlo(paper_plan, Uncertainty.none(), samples=2, seed=1, closed_loop=False)
    dragged = monte_carlo(
        paper_plan,
        Uncertainty.from_dict(
            {**Uncertainty.none().to_dict(), "payload_ballistic_coefficient_kg_per_m2": 50.0}
        ),
        samples=2,
        seed=1,
        closed_loop=False,
    )
    assert (dragged.open_loop.along < plain.open_loop.along - 0.02).all()


@pytest.mark.parametrize("model", ["pump", "bucket"])
def test_gradual_release_without_uncertainty_lands_where_verify_lands(planner, model):
    # The first parcel on the target, and the centroid of the parcels where verify's
    # fine re-flight (eq. 9 / eq. 11 integrated in the mass) puts it.
    result = planner.plan(
        {
            "payload": {"mass_kg": 0.85, "release": {"model": model}},
            "constraints": {"heading_deg": 0.0},
        }
    )
    assert result.status == "optimal", result.reason
    plan = in_planning_model(result.manoeuvre)
    checked = verify(plan, Flights())
    mc = monte_carlo(plan, Uncertainty.none(), samples=2, seed=1)
    for outcomes in (mc.open_loop, mc.closed_loop, mc.closed_loop_time_trigger):
        assert np.abs(outcomes.along - checked.impact_px).max() < 0.03
        assert np.abs(outcomes.centroid_along - checked.centroid_px).max() < 0.03
        assert np.abs(outcomes.min_clearance - checked.min_clearance_m).max() < 0.02
    figures = assess(result, Uncertainty(), samples=30, seed=1)
    assert set(figures["closed_loop"]["centroid"]) == {
        "landing_along_m",
        "landing_cross_m",
        "cep50_m",
        "cep90_m",
    }


def test_without_uncertainty_the_clearance_band_is_the_plans_own_clearance(paper_planning_plan):
    plan = paper_planning_plan
    result = monte_carlo(plan, Uncertainty.none(), samples=3, seed=1)
    rise = float(plan.plane.rise)
    nominal = plan.states[:, 2] - rise * plan.states[:, 0]  # eq. 18 on the track
    nodes = len(plan.node_times)
    for outcomes in (result.open_loop, result.closed_loop, result.closed_loop_time_trigger):
        band = assess_band(outcomes)
        # The plan's nodes, then the pull-out's tail after t_f while a flight is not safe.
        assert np.allclose(band["time_s"][:nodes], plan.node_times, atol=1e-4)
        assert (np.array(band["time_s"][nodes:]) > plan.final_time).all()
        assert np.abs(np.array(band["p05_m"][:nodes]) - nominal).max() < 0.02
        assert np.abs(np.array(band["p50_m"][:nodes]) - nominal).max() < 0.02


def test_the_band_sits_above_the_least_clearance_quantile_and_in_order(paper_plan):
    # At every time each flight is at least as high as its own lowest point, so the
    # band's 5 % at any time is at least the 5 % of the flights' least clearance.
    result = monte_carlo(paper_plan, Uncertainty(), samples=80, seed=3)
    for outcomes in (result.open_loop, result.closed_loop):
        band = assess_band(outcomes)
        p05, p50 = np.array(band["p05_m"]), np.array(band["p50_m"])
        assert (p05 <= p50 + 1e-12).all()
        assert p05.min() >= np.quantile(outcomes.min_clearance, 0.05) - 1e-4  # rounded to 0.1 mm
        # And it is a real band: the samples spread at some time.
        assert (p50 - p05).max() > 0.05


def assess_band(outcomes):
    from planner.risk.figures import clearance_band

    return clearance_band(outcomes.clearance_times, outcomes.clearance)


def test_one_tracker_for_the_three_flights_changes_no_figure(paper_plan):
    # assess builds the tracker once for the Monte Carlo, the model-form gap and the
    # sampled flights; each building its own gives the very same figures.
    u = Uncertainty()
    shared = assess(paper_plan, u, samples=30, seed=4, sample_flights=2)
    alone = risk_dict(monte_carlo(paper_plan, u, 30, 4))
    alone["model_form"] = model_form(paper_plan)
    alone["sample_flights"] = sampled_flights(paper_plan, u, 30, 4, 2)
    assert shared == alone
