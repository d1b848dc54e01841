"""A plan as uPlot charts (viewer.plots.charts): reference lines from the envelope, units."""

import math

import numpy as np
import pytest

from viewer.plots import charts


def by_label(chart):
    return {s["label"]: column for s, column in zip(chart.series, chart.data, strict=True)}


def test_every_chart_has_one_series_per_column_of_equal_length(plan):
    for chart in charts.plan_charts(plan):
        assert len(chart.series) == len(chart.data) >= 2
        assert {len(column) for column in chart.data} == {len(plan.trajectory)}
        np.testing.assert_allclose(chart.data[0], [s.t_s for s in plan.trajectory])


def test_speed_chart_has_v_nd_and_v_max_lines(plan):
    speed = by_label(charts.plan_charts(plan)[0])
    np.testing.assert_allclose(speed["v_nd (m/s)"], plan.envelope.loaded.v_nd_mps)
    np.testing.assert_allclose(speed["v_max (m/s)"], plan.envelope.loaded.v_max_mps)
    # v_x is the velocity along the heading's x_T.
    psi = math.radians(plan.heading_deg)
    expected = [
        s.velocity_mps[0] * math.sin(psi) + s.velocity_mps[1] * math.cos(psi)
        for s in plan.trajectory
    ]
    np.testing.assert_allclose(speed["v_x (m/s)"], expected)
    np.testing.assert_allclose(speed["v_z (m/s)"], [s.velocity_mps[2] for s in plan.trajectory])


def test_a_vehicle_that_cannot_hover_has_no_v_nd_line(plan):
    loaded = plan.envelope.loaded.model_copy(update={"v_nd_mps": None, "theta_nd_rad": None})
    envelope = plan.envelope.model_copy(update={"loaded": loaded})
    speed = by_label(
        charts.speed_chart(
            plan.model_copy(update={"envelope": envelope}), charts.Trajectory.from_plan(plan)
        )
    )
    assert "v_nd (m/s)" not in speed and "v_max (m/s)" in speed


def test_pitch_in_degrees_thrust_with_its_limit_and_mass(plan):
    _, _, pitch, thrust, mass = (by_label(c) for c in charts.plan_charts(plan))
    np.testing.assert_allclose(
        pitch["theta (deg)"], [math.degrees(s.pitch_rad) for s in plan.trajectory]
    )
    np.testing.assert_allclose(
        pitch["theta_ref (deg)"], [math.degrees(s.pitch_ref_rad) for s in plan.trajectory]
    )
    np.testing.assert_allclose(thrust["usable (N)"], plan.envelope.usable_thrust_n)
    np.testing.assert_allclose(thrust["f_th (N)"], [s.thrust_n for s in plan.trajectory])
    np.testing.assert_allclose(mass["m (kg)"], [s.mass_kg for s in plan.trajectory])


def test_reference_lines_are_dashed_and_titles_carry_the_release_time(plan):
    speed = charts.plan_charts(plan)[0]
    dashed = {s["label"] for s in speed.series if "dash" in s}
    assert dashed == {"v_nd (m/s)", "v_max (m/s)"}
    assert f"{plan.release.time_s:.2f} s" in charts.chart_title(speed, plan)


def test_height_above_terrain_is_z_minus_the_slope_with_h_min(pump_plan):
    columns = {c.key: by_label(c) for c in charts.plan_charts(pump_plan)}
    terrain = pump_plan.request.environment.terrain
    r = (
        terrain.grade_percent
        / 100
        * np.array(
            [
                math.sin(math.radians(terrain.uphill_bearing_deg)),
                math.cos(math.radians(terrain.uphill_bearing_deg)),
            ]
        )
    )
    expected = [s.position_m[2] - r @ s.position_m[:2] for s in pump_plan.trajectory]
    np.testing.assert_allclose(columns["height"]["h (m)"], expected)
    np.testing.assert_allclose(
        columns["height"]["h_min (m)"], pump_plan.request.constraints.min_clearance_m
    )


def test_stage_bands_and_the_release_line_mark_the_release(pump_plan):
    for chart in charts.plan_charts(pump_plan):
        columns = by_label(chart)
        stages = np.array([s.stage for s in pump_plan.trajectory])
        np.testing.assert_array_equal(columns["release stage"], stages == "release")
        np.testing.assert_array_equal(columns["recovery stage"], stages == "recovery")
        line = columns["release"]
        assert line.sum() == 1.0
        t_line = pump_plan.trajectory[int(np.argmax(line))].t_s
        assert abs(t_line - pump_plan.release.time_s) <= pump_plan.dt_s
        marks = [s for s in chart.series if "stage" in s["label"] or s["label"] == "release"]
        assert all(s.get("scale") == charts.STAGE_SCALE for s in marks)


def test_every_axis_is_labelled_with_its_unit(plan):
    for chart in charts.plan_charts(plan):
        x, y, stage = charts.chart_axes(chart)
        assert x["label"] == "t (s)" and stage["show"] is False
        # The y axis is short enough not to be cut (a unit); the title names the quantity.
        assert y["label"] in {"m/s", "m", "deg", "N", "kg"}
        assert chart.title.endswith(f"({y['label']})")
        assert len(y["label"]) <= 4


def test_every_curve_is_labelled_with_its_unit(plan):
    for chart in charts.plan_charts(plan):
        curves = [s["label"] for s in chart.series[1:] if s.get("scale") != charts.STAGE_SCALE]
        assert curves and all(label.endswith(")") and " (" in label for label in curves)


def test_the_now_line_stands_at_the_given_time_and_leaves_the_curves_as_they_were(plan):
    chart = charts.plan_charts(plan)[1]
    t = chart.data[0]
    now_s = float(0.37 * t[0] + 0.63 * t[-1])
    drawn = charts.with_now_line(chart, now_s)
    assert charts.now_time(drawn) == pytest.approx(now_s)
    assert charts.now_time(chart) is None
    columns = by_label(drawn)
    now = columns["now"]
    k = int(np.flatnonzero(np.isfinite(now))[0])
    # Two samples at now_s carry the vertical stroke over the whole stage scale, 0 to 1.
    np.testing.assert_array_equal(np.flatnonzero(np.isfinite(now)), [k, k + 1])
    np.testing.assert_array_equal(now[k : k + 2], [0.0, 1.0])
    np.testing.assert_array_equal(drawn.data[0][k : k + 2], [now_s, now_s])
    now_series = drawn.series[-1]
    assert now_series["scale"] == charts.STAGE_SCALE and now_series["stroke"] == charts.NOW_COLOR
    # Each curve gets the point of its own polyline at now_s: drawn as before.
    for label, column in by_label(chart).items():
        np.testing.assert_array_equal(np.delete(columns[label], [k, k + 1]), column)
        expected = np.interp(now_s, t, column)
        np.testing.assert_allclose(columns[label][k : k + 2], expected)
    assert np.all(np.diff(drawn.data[0]) >= 0), "time still ascends"


def test_the_now_line_stays_on_the_chart_outside_the_plan(plan):
    chart = charts.plan_charts(plan)[0]
    t = chart.data[0]
    assert charts.now_time(charts.with_now_line(chart, t[-1] + 5.0)) == t[-1]
    assert charts.now_time(charts.with_now_line(chart, t[0] - 5.0)) == t[0]
