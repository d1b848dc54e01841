"""viewer.plots.overlay: plan A's and plan B's curves on one chart per quantity."""

import numpy as np
import pytest

from viewer.geometry.trajectory import Trajectory
from viewer.plots import charts, overlay


@pytest.fixture
def pair(plan, pump_plan):
    """A longer plan (the pump's release stage adds 0.4 s) as B."""
    return plan, pump_plan


def own_curves(plan):
    """Each chart's non-reference curves of one plan: {chart key: {label: column}}."""
    own = charts.quantity_charts(plan, Trajectory.from_plan(plan))
    return {
        c.key: {s["label"]: col for s, col in zip(c.series, c.data, strict=True) if "dash" not in s}
        for c in own
    }


def test_one_overlay_per_quantity_of_the_plots_tab_with_a_and_b_labelled(pair):
    a, b = pair
    overlaid = overlay.overlay_charts(a, b)
    keys = [c.key for c in charts.plan_charts(a)]
    assert [c.key for c in overlaid] == [f"ab-{k}" for k in keys]
    for chart in overlaid:
        labels = [s["label"] for s in chart.series[1:]]
        a_labels = [x for x in labels if x.startswith("A ")]
        b_labels = [x for x in labels if x.startswith("B ")]
        assert a_labels and [x[2:] for x in a_labels] == [x[2:] for x in b_labels]
        assert len(labels) == len(a_labels) + len(b_labels)
        strokes = {s["label"][0]: s["stroke"] for s in chart.series[1:]}
        assert strokes == overlay.OVERLAY_COLORS and strokes["A"] != strokes["B"]
        assert len(chart.series) == len(chart.data)
        assert {len(column) for column in chart.data} == {len(chart.data[0])}
    speed = overlaid[0]
    assert [s["label"] for s in speed.series[1:]] == [
        "A v_x (m/s)",
        "A v_z (m/s)",
        "B v_x (m/s)",
        "B v_z (m/s)",
    ]


def test_each_plans_series_are_its_own_curves_on_the_time_since_its_start(pair):
    a, b = pair
    for tag, plan in (("A", a), ("B", b)):
        t_own = np.array([s.t_s for s in plan.trajectory])
        t_own = t_own - t_own[0]
        for chart, (key, curves) in zip(
            overlay.overlay_charts(a, b), own_curves(plan).items(), strict=True
        ):
            assert chart.key == f"ab-{key}"
            grid = chart.data[0]
            assert grid[0] == 0.0 and np.all(np.diff(grid) > 0)
            columns = {s["label"]: c for s, c in zip(chart.series, chart.data, strict=True)}
            for label, own in curves.items():
                if label == "t (s)":
                    continue
                overlaid = columns[f"{tag} {label}"]
                at_own_samples = np.interp(t_own, grid, overlaid)
                np.testing.assert_allclose(at_own_samples, own, atol=1e-9)
                # Past its own end a plan draws nothing.
                assert np.isnan(overlaid[grid > t_own[-1] + 1e-9]).all()
                assert np.isfinite(overlaid[grid <= t_own[-1]]).all()


def test_the_shorter_plan_stops_where_it_ends(pair):
    a, b = pair
    speed = overlay.overlay_charts(a, b)[0]
    columns = {s["label"]: c for s, c in zip(speed.series, speed.data, strict=True)}
    end_a = a.trajectory[-1].t_s - a.trajectory[0].t_s
    end_b = b.trajectory[-1].t_s - b.trajectory[0].t_s
    assert end_b > end_a
    assert speed.data[0][-1] == pytest.approx(end_b)
    assert np.isnan(columns["A v_x (m/s)"][-1]) and np.isfinite(columns["B v_x (m/s)"][-1])
