"""A plan as uPlot charts: speed, pitch, thrust and mass over time (the paper's Figs. 4-6).

Each chart is a :class:`Chart`: a title, the data columns (time first) and one
uPlot series per column, ready for ``server.gui.add_uplot``. Reference lines
are constant series, dashed, as in the paper: v_nd and v_max on the speed
chart (magenta), the usable thrust on the thrust chart (red).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from viser import uplot

import schemas
from viewer.terrain import unit_vector
from viewer.trajectory import Trajectory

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
        series.append(_line("v_nd", ENVELOPE_COLOR, dashed=True))
    data.append(_constant(t, loaded.v_max_mps))
    series.append(_line("v_max", ENVELOPE_COLOR, dashed=True))
    return Chart("speed", "Speed (m/s)", tuple(data), tuple(series))


def pitch_chart(trajectory: Trajectory) -> Chart:
    """theta and theta_ref (eq. 6), in degrees."""
    return Chart(
        "pitch",
        "Pitch (deg)",
        (trajectory.t_s, np.degrees(trajectory.pitch_rad), np.degrees(trajectory.pitch_ref_rad)),
        (
            _time_series(),
            _line("theta", "#ff7f0e"),
            _line("theta_ref", "#7f7f7f", dashed=True),
        ),
    )


def thrust_chart(plan: schemas.Plan, trajectory: Trajectory) -> Chart:
    """f_th with the usable-thrust limit the planner may not exceed."""
    t = trajectory.t_s
    return Chart(
        "thrust",
        "Thrust (N)",
        (t, trajectory.thrust_n, _constant(t, plan.envelope.usable_thrust_n)),
        (_time_series(), _line("f_th", "#1f77b4"), _line("usable", LIMIT_COLOR, dashed=True)),
    )


def mass_chart(trajectory: Trajectory) -> Chart:
    """Total mass over time: the step or the ramp of the release model (Fig. 4)."""
    return Chart(
        "mass",
        "Mass (kg)",
        (trajectory.t_s, trajectory.mass_kg),
        (_time_series(), _line("m (kg)", "#8c564b")),
    )


def plan_charts(plan: schemas.Plan) -> list[Chart]:
    """The four charts of one plan, in the order the GUI shows them."""
    trajectory = Trajectory.from_plan(plan)
    return [
        speed_chart(plan, trajectory),
        pitch_chart(trajectory),
        thrust_chart(plan, trajectory),
        mass_chart(trajectory),
    ]


def chart_title(chart: Chart, plan: schemas.Plan) -> str:
    """The title with the release time, since uPlot has no vertical marker line."""
    if plan.release is None or not math.isfinite(plan.release.time_s):
        return chart.title
    return f"{chart.title}, release at {plan.release.time_s:.2f} s"
