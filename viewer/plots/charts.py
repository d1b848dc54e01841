"""A plan as uPlot charts: speed, pitch, thrust and mass over time (the paper's Figs. 4-6).

Each chart is a :class:`Chart`: a title, the data columns (time first) and one
uPlot series per column, ready for ``server.gui.add_uplot``. Reference lines
are constant series, dashed, as in the paper: v_nd and v_max on the speed
chart (magenta), the usable thrust on the thrust chart (red). The animation's
time is a vertical "now" line (:func:`with_now_line`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from viser import uplot

import schemas
from viewer.geometry.manoeuvre import plan_gradient
from viewer.geometry.terrain import height, unit_vector
from viewer.geometry.trajectory import STAGES, Trajectory

REFERENCE_DASH = (6.0, 4.0)
ENVELOPE_COLOR = "#d020d0"
"""Magenta, as the v_nd and v_max lines of the paper's Figs. 5 and 6."""
LIMIT_COLOR = "#e02020"
"""Red, as the usable-thrust line of the paper's Figs. 5 and 6."""
CURSOR_SYNC_KEY = "firedrop-plan"
"""All charts share one cursor, so a time read off one is read off all."""


@dataclass(frozen=True)
class Chart:
    """One uPlot chart: ``data[0]`` is time, ``data[k]`` is drawn as ``series[k]``."""

    key: str
    title: str
    data: tuple[npt.NDArray[np.float64], ...]
    series: tuple[uplot.Series, ...]
    y_label: str = ""
    """The y axis's unit (the title names the quantities: a long axis label is cut off in
    a chart a panel wide); the x axis is always ``t (s)``."""


def _time_series() -> uplot.Series:
    return uplot.Series(label="t (s)")


def _line(label: str, stroke: str, *, dashed: bool = False, width: float = 2.0) -> uplot.Series:
    series = uplot.Series(label=label, stroke=stroke, width=width)
    if dashed:
        series["dash"] = REFERENCE_DASH
        series["width"] = 1.5
    return series


def _constant(t: npt.NDArray[np.float64], value: float) -> npt.NDArray[np.float64]:
    return np.full_like(t, value)


def speed_chart(plan: schemas.Plan, trajectory: Trajectory) -> Chart:
    """v_x along the heading and v_z, with v_nd (loaded, eq. 4) and v_max (eq. 5)."""
    t = trajectory.t_s
    x_t = unit_vector(plan.heading_deg or 0.0)
    v_along = trajectory.velocity_mps[:, :2] @ x_t
    data = [t, v_along, trajectory.velocity_mps[:, 2]]
    series = [_time_series(), _line("v_x (m/s)", "#1f77b4"), _line("v_z (m/s)", "#2ca02c")]
    loaded = plan.envelope.loaded
    if loaded.v_nd_mps is not None:
        data.append(_constant(t, loaded.v_nd_mps))
        series.append(_line("v_nd (m/s)", ENVELOPE_COLOR, dashed=True))
    data.append(_constant(t, loaded.v_max_mps))
    series.append(_line("v_max (m/s)", ENVELOPE_COLOR, dashed=True))
    return Chart("speed", "Speed: v_x, v_z (m/s)", tuple(data), tuple(series), "m/s")


def pitch_chart(trajectory: Trajectory) -> Chart:
    """theta and theta_ref (eq. 6), in degrees."""
    return Chart(
        "pitch",
        "Pitch: theta, theta_ref (deg)",
        (trajectory.t_s, np.degrees(trajectory.pitch_rad), np.degrees(trajectory.pitch_ref_rad)),
        (
            _time_series(),
            _line("theta (deg)", "#ff7f0e"),
            _line("theta_ref (deg)", "#7f7f7f", dashed=True),
        ),
        "deg",
    )


def thrust_chart(plan: schemas.Plan, trajectory: Trajectory) -> Chart:
    """f_th with the usable-thrust limit the planner may not exceed."""
    t = trajectory.t_s
    return Chart(
        "thrust",
        "Thrust: f_th (N)",
        (t, trajectory.thrust_n, _constant(t, plan.envelope.usable_thrust_n)),
        (
            _time_series(),
            _line("f_th (N)", "#1f77b4"),
            _line("usable (N)", LIMIT_COLOR, dashed=True),
        ),
        "N",
    )


def mass_chart(trajectory: Trajectory) -> Chart:
    """Total mass over time: the step or the ramp of the release model (Fig. 4)."""
    return Chart(
        "mass",
        "Mass: m (kg)",
        (trajectory.t_s, trajectory.mass_kg),
        (_time_series(), _line("m (kg)", "#8c564b")),
        "kg",
    )


def height_chart(plan: schemas.Plan, trajectory: Trajectory) -> Chart:
    """Height above the sloped terrain, z - r . (x, y), with h_min dashed (eq. 18): the
    clearance the paper's Fig. 3 shows as the gap between path and ground."""
    t = trajectory.t_s
    r = plan_gradient(plan)
    above = trajectory.position_m[:, 2] - height(r, trajectory.position_m[:, :2])
    h_min = plan.request.constraints.min_clearance_m
    return Chart(
        "height",
        "Height above terrain: h (m)",
        (t, above, _constant(t, h_min)),
        (
            _time_series(),
            _line("h (m)", "#17becf"),
            _line("h_min (m)", LIMIT_COLOR, dashed=True),
        ),
        "m",
    )


STAGE_SCALE = "stage"
"""A hidden 0-1 scale the stage bands and the release line are drawn on."""
STAGE_FILLS = {"release": "rgba(44, 160, 44, 0.16)", "recovery": "rgba(0, 0, 0, 0.07)"}
"""The stage bands, in the path's stage colours (green release, black recovery), faint."""
RELEASE_LINE_COLOR = "#2ca02c"


def stage_overlay(
    trajectory: Trajectory, release_time_s: float | None
) -> tuple[list[npt.NDArray[np.float64]], list[uplot.Series]]:
    """Columns and series of the stage bands (1 inside the stage, 0 outside) and of the
    release line (a one-sample spike at the release), all on :data:`STAGE_SCALE`.

    uPlot has no vertical markers; a filled step of a hidden scale is one.
    """
    data, series = [], []
    for stage, fill in STAGE_FILLS.items():
        inside = (trajectory.stage == STAGES.index(stage)).astype(np.float64)
        if inside.any():
            data.append(inside)
            series.append(
                uplot.Series(
                    label=f"{stage} stage",
                    scale=STAGE_SCALE,
                    fill=fill,
                    stroke="rgba(0,0,0,0)",
                    width=0,
                )
            )
    if release_time_s is not None and math.isfinite(release_time_s):
        line = np.zeros_like(trajectory.t_s)
        line[int(np.argmin(np.abs(trajectory.t_s - release_time_s)))] = 1.0
        data.append(line)
        series.append(
            uplot.Series(label="release", scale=STAGE_SCALE, stroke=RELEASE_LINE_COLOR, width=2)
        )
    return data, series


def with_stages(chart: Chart, trajectory: Trajectory, release_time_s: float | None) -> Chart:
    """``chart`` with the stage bands and the release line behind its curves."""
    data, series = stage_overlay(trajectory, release_time_s)
    return Chart(
        chart.key,
        chart.title,
        chart.data + tuple(data),
        chart.series + tuple(series),
        chart.y_label,
    )


def chart_axes(chart: Chart) -> tuple[uplot.Axis, ...]:
    """Axis labels with units; the stage scale has no axis."""
    return (
        uplot.Axis(label="t (s)"),
        uplot.Axis(label=chart.y_label),
        uplot.Axis(scale=STAGE_SCALE, show=False),
    )


CHART_SCALES: dict[str, uplot.Scale] = {
    "x": uplot.Scale(time=False),
    STAGE_SCALE: uplot.Scale(auto=False, range=(0.0, 1.0)),
}


def quantity_charts(plan: schemas.Plan, trajectory: Trajectory) -> list[Chart]:
    """The five charts of one plan, in the order the GUI shows them, without marks."""
    return [
        speed_chart(plan, trajectory),
        height_chart(plan, trajectory),
        pitch_chart(trajectory),
        thrust_chart(plan, trajectory),
        mass_chart(trajectory),
    ]


def plan_charts(plan: schemas.Plan) -> list[Chart]:
    """The five charts of one plan, in the order the GUI shows them, with stage bands."""
    trajectory = Trajectory.from_plan(plan)
    release_s = None if plan.release is None else plan.release.time_s
    return [with_stages(c, trajectory, release_s) for c in quantity_charts(plan, trajectory)]


NOW_LABEL = "now"
NOW_COLOR = "#e6007e"
"""A strong pink, unlike every curve and band: where the animation is."""


def now_series() -> uplot.Series:
    """The "now" line's series: on the stage scale, no points (it has two samples)."""
    return uplot.Series(
        label=NOW_LABEL, scale=STAGE_SCALE, stroke=NOW_COLOR, width=2, points={"show": False}
    )


def with_now_line(chart: Chart, t_s: float) -> Chart:
    """``chart`` with a vertical line at the animation's time ``t_s`` (clamped to the chart).

    uPlot has one y per x and no markers: two samples are inserted at ``t_s``, every other
    column interpolated there (so each curve is drawn as before), and the "now" column is
    0 then 1 at them and NaN elsewhere. The canvas skips a non-finite point, so only the
    vertical stroke from the bottom to the top of the stage scale shows.
    """
    t = chart.data[0]
    now_s = float(np.clip(t_s, t[0], t[-1]))
    k = int(np.searchsorted(t, now_s, side="right"))
    columns = [np.insert(c, k, np.full(2, np.interp(now_s, t, c))) for c in chart.data]
    now = np.full(len(t) + 2, np.nan)
    now[k : k + 2] = (0.0, 1.0)
    return Chart(
        chart.key, chart.title, (*columns, now), (*chart.series, now_series()), chart.y_label
    )


def now_time(chart: Chart) -> float | None:
    """Where ``chart``'s now line stands, if it has one (what the browser draws)."""
    labels = [s.get("label") for s in chart.series]
    if NOW_LABEL not in labels:
        return None
    now = chart.data[labels.index(NOW_LABEL)]
    return float(chart.data[0][np.isfinite(now)][0])


def chart_title(chart: Chart, plan: schemas.Plan) -> str:
    """The title with the release time (the green line)."""
    if plan.release is None or not math.isfinite(plan.release.time_s):
        return chart.title
    return f"{chart.title}, release at {plan.release.time_s:.2f} s"
