"""viewer.plots.timeline: per vehicle a stepped line at its activity where the sortie's
events put it, the time drawn adding up to the timeline's figures, the releases as points."""

from __future__ import annotations

import numpy as np
from made_up_sorties import make_sortie

from viewer.plots.timeline import BAND, LEVELS, intervals, timeline_axes, timeline_chart


def columns(chart) -> dict[str, np.ndarray]:
    return {s["label"]: np.asarray(d, float) for s, d in zip(chart.series, chart.data, strict=True)}


def test_each_vehicle_s_line_is_at_its_activity_between_its_events():
    sortie, _ = make_sortie()
    data = columns(timeline_chart(sortie))
    t = data["t (s)"]
    assert (np.diff(t) > 0).all()
    # Every value is a number: uPlot bridges what it cannot draw.
    assert np.isfinite(data["alpha"]).all() and np.isfinite(data["bravo"]).all()
    (alpha, bravo) = sortie.timeline
    spans = intervals(sortie)
    assert {(s.vehicle, s.activity) for s in spans} == {(0, "transit"), (0, "drop"), (0, "refill")}
    for span in spans:
        inside = (t >= span.start_s) & (t < span.end_s)
        assert inside.any()
        assert (data["alpha"][inside] == LEVELS[span.activity]).all(), span
    # Bravo flies nothing (its only drop was not planned): at base in its own band.
    assert (data["bravo"] == BAND + LEVELS["at base"]).all()
    # Home after its last trip, alpha is at base again.
    assert data["alpha"][t >= alpha.end_s][-1] == LEVELS["at base"]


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


def test_the_releases_are_points_at_their_times_on_the_drop_level():
    sortie, _ = make_sortie()
    data = columns(timeline_chart(sortie))
    shown = ~np.isnan(data["release"])
    assert data["t (s)"][shown].tolist() == [34.0, 147.0]
    assert (data["release"][shown] == LEVELS["drop"]).all()


def test_the_y_axis_names_each_vehicle_s_levels():
    sortie, _ = make_sortie()
    _, y = timeline_axes(sortie)
    assert y["splits"] == tuple(float(v) for v in range(2 * BAND))
    assert y["values"][:4] == ("at base", "refill", "transit", "alpha drop")
    assert y["values"][7] == "bravo drop"
