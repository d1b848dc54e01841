"""viewer.plots.timeline: a row per vehicle, its transit, drops and refills where the
sortie's events put them, and the releases as points."""

from __future__ import annotations

import numpy as np
from made_up_sorties import make_sortie

from viewer.plots.timeline import intervals, timeline_chart


def columns(chart) -> dict[str, np.ndarray]:
    return {s["label"]: np.asarray(d, float) for s, d in zip(chart.series, chart.data, strict=True)}


def test_each_interval_is_drawn_on_its_row_and_broken_between_intervals():
    sortie, _ = make_sortie()
    chart = timeline_chart(sortie)
    data = columns(chart)
    t = data["t (s)"]
    assert (np.diff(t) > 0).all()
    spans = intervals(sortie)
    assert {(s.vehicle, s.activity) for s in spans} == {(0, "transit"), (0, "drop"), (0, "refill")}
    for span in spans:
        column = data[f"alpha {span.activity}"]
        inside = (t >= span.start_s) & (t <= span.end_s)
        assert (column[inside] == 1.0).all(), span
    # Two transits of one trip (out, home) are not joined across the drop between them.
    transit = data["alpha transit"]
    assert np.isnan(transit[(t > 30.0) & (t < 38.0)]).all()
    assert chart.title == "Timeline: rows 1 alpha, 2 bravo"


def test_the_drawn_time_adds_up_to_the_timeline_s_figures():
    sortie, _ = make_sortie()
    spans = intervals(sortie)
    (alpha, _) = sortie.timeline
    for activity, figure in (
        ("transit", alpha.transit_s),
        ("drop", alpha.manoeuvre_s),
        ("refill", alpha.refill_s),
    ):
        drawn = sum(s.end_s - s.start_s for s in spans if s.activity == activity)
        assert drawn == figure, activity


def test_the_releases_are_points_at_their_times():
    sortie, _ = make_sortie()
    data = columns(timeline_chart(sortie))
    released = data["t (s)"][~np.isnan(data["release"])]
    assert released.tolist() == [34.0, 147.0]
