"""The flown path's geometry: the report's samples joined in order, labelled where the
flight left the plan most, and the predicted landing where the report puts it."""

from __future__ import annotations

import numpy as np
from made_up_flights import BULGE_M, make_flight
from made_up_plans import make_plan

from viewer.geometry.flown import flown_geometry
from viewer.geometry.trajectory import Trajectory
from viewer.text.flown import flight_rows


def test_the_flown_path_joins_the_reports_samples_and_hangs_its_label_at_the_widest_gap():
    plan = make_plan(plan_id="p1")
    flight = make_flight(plan)
    planned = Trajectory.from_plan(plan).position_m
    geometry = flown_geometry(flight.report, planned)
    assert geometry is not None
    samples = np.array([s.position_m for s in flight.report.flown])
    assert np.array_equal(geometry.positions_m, samples)
    assert geometry.segments.shape == (len(samples) - 1, 2, 3)
    assert np.array_equal(geometry.segments[:, 0], samples[:-1])
    assert np.array_equal(geometry.segments[:, 1], samples[1:])
    # The label hangs over the sample farthest from the plan: the bulge's crest.
    gaps = np.linalg.norm(samples[:, None] - planned[None], axis=-1).min(axis=1)
    crest = samples[int(np.argmax(gaps))]
    assert np.allclose(geometry.label_at_m, crest + [0.0, 0.0, 0.5])
    assert gaps.max() > 0.5 * BULGE_M
    assert np.allclose(geometry.landing_m, [0.3, -0.4, 0.0]) and geometry.miss_m == 0.5


def test_a_flight_without_a_track_draws_nothing_and_the_words_say_the_miss():
    plan = make_plan(plan_id="p1")
    flight = make_flight(plan)
    empty = flight.report.model_copy(update={"flown": flight.report.flown[:1]})
    assert flown_geometry(empty) is None
    rows = dict(flight_rows(flight, count=2))
    assert rows["Miss (flown)"] == "0.50 m"
    assert rows["Landing (flown)"] == "0.30 m E, 0.40 m S of the target"
    assert rows["Flown"].startswith("flown on px4 (OFFBOARD), 2026-12-24 12:00 UTC; 2 flights")
