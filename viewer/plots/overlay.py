"""Two kept plans' charts overlaid, A and B, for the Compare tab.

Each overlay chart shows one quantity of :func:`viewer.plots.charts.quantity_charts` (speed,
height above terrain, pitch, thrust, mass) for both plans, on time since each plan's
start: A in blue, B in red, every series labelled with its plan. Only the curves are
overlaid; the reference lines (v_nd, h_min, theta_ref, usable thrust) belong to one plan
each and stay on the Plots tab.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from viser import uplot

import schemas
from viewer.geometry.trajectory import Trajectory
from viewer.plots.charts import Chart, quantity_charts

OVERLAY_COLORS = {"A": "#1f77b4", "B": "#d62728"}
"""A blue, B red: told apart at a glance, and apart from the plots' green release marks."""
SECOND_CURVE_DASH = (2.0, 3.0)
"""A chart's second curve of one plan (v_z after v_x) is dotted in that plan's colour."""


def curves(chart: Chart) -> list[tuple[uplot.Series, npt.NDArray[np.float64]]]:
    """The chart's own quantities: its series after time that are not dashed references."""
    return [
        (s, column)
        for s, column in zip(chart.series[1:], chart.data[1:], strict=True)
        if "dash" not in s
    ]


def resampled(
    t_s: npt.NDArray[np.float64], column: npt.NDArray[np.float64], grid_s: npt.NDArray[np.float64]
) -> npt.NDArray[np.float64]:
    """``column`` (sampled at ``t_s``) on ``grid_s``: linear inside, NaN past either end.

    A plan's curve is drawn unchanged (each grid point lies on its polyline) and stops at
    its plan's end: the canvas skips NaN points, and uPlot's ranges ignore them.
    """
    return np.interp(grid_s, t_s, column, left=np.nan, right=np.nan)


def overlay_chart(a: Chart, b: Chart) -> Chart:
    """The same chart of two plans on one time axis: time since each plan's start (s)."""
    t_a, t_b = a.data[0] - a.data[0][0], b.data[0] - b.data[0][0]
    grid = np.union1d(t_a, t_b)
    data: list[npt.NDArray[np.float64]] = [grid]
    series = [uplot.Series(label="t since start (s)")]
    for tag, chart, t_s in (("A", a, t_a), ("B", b, t_b)):
        for k, (curve, column) in enumerate(curves(chart)):
            line = uplot.Series(
                label=f"{tag} {curve['label']}", stroke=OVERLAY_COLORS[tag], width=2.0
            )
            if k > 0:
                line["dash"] = SECOND_CURVE_DASH
            data.append(resampled(t_s, column, grid))
            series.append(line)
    return Chart(f"ab-{a.key}", f"{a.title}: A and B", tuple(data), tuple(series), a.y_label)


def overlay_charts(a: schemas.Plan, b: schemas.Plan) -> list[Chart]:
    """Plan A's and plan B's charts overlaid, one per quantity of the Plots tab."""
    charts_a = quantity_charts(a, Trajectory.from_plan(a))
    charts_b = quantity_charts(b, Trajectory.from_plan(b))
    return [overlay_chart(ca, cb) for ca, cb in zip(charts_a, charts_b, strict=True)]


def overlay_axes(chart: Chart) -> tuple[uplot.Axis, ...]:
    """Time since each plan's start, and the chart's quantity with its unit."""
    return (uplot.Axis(label="t since start (s)"), uplot.Axis(label=chart.y_label))
