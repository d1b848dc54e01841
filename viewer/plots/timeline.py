"""A sortie's timeline as one uPlot chart: a row per vehicle, its time in transit, in the
drops and refilling.

Vehicle k's row is drawn at height k + 1. Each (vehicle, activity) pair is one series,
defined (at its row) at the ends of that vehicle's intervals of that activity and empty
(None, a gap uPlot does not bridge) between them; the x column holds every interval's ends
and midpoints, so an interval of one activity never joins the next of the same one.
Releases are points on the row. From the sortie's events (docs/sorties.md, "Timeline").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from viser import uplot

import schemas
from viewer.geometry.sortie import vehicle_color
from viewer.plots.charts import Chart

ACTIVITIES: dict[str, tuple[str, str]] = {
    "leave_base": ("transit", "start_drop"),
    "start_drop": ("drop", "end_drop"),
    "end_drop": ("transit", "at_base"),
    "at_base": ("refill", "refilled"),
}
"""An event that opens an interval: the activity, and the event that closes it."""
WIDTHS = {"transit": 2.0, "drop": 9.0, "refill": 5.0}
DASHES = {"transit": (4.0, 3.0)}
"""Transit thin and dashed, a drop thick, a refill between: one colour per vehicle, as
its route in the scene."""


@dataclass(frozen=True)
class Interval:
    vehicle: int
    activity: str
    start_s: float
    end_s: float


def intervals(sortie: schemas.Sortie) -> list[Interval]:
    """Each vehicle's transit, drop and refill intervals, from its timeline's events."""
    names = [v.name for v in sortie.request.vehicles]
    found = []
    for timeline in sortie.timeline:
        row = names.index(timeline.vehicle)
        events = timeline.events
        for k, event in enumerate(events):
            if event.event not in ACTIVITIES:
                continue
            activity, closing = ACTIVITIES[event.event]
            end = next((e for e in events[k + 1 :] if e.event == closing), None)
            if end is not None:
                found.append(Interval(row, activity, event.t_s, end.t_s))
    return found


def _hex(color: tuple[int, int, int]) -> str:
    return "#{:02x}{:02x}{:02x}".format(*color)


def releases(sortie: schemas.Sortie) -> list[tuple[float, int]]:
    """(t_s, vehicle row) of every release."""
    names = [v.name for v in sortie.request.vehicles]
    return [
        (e.t_s, names.index(tl.vehicle))
        for tl in sortie.timeline
        for e in tl.events
        if e.event == "release"
    ]


def _activity_series(
    t: np.ndarray, spans: list[Interval], row: int, name: str
) -> list[tuple[np.ndarray, uplot.Series]]:
    found = []
    for activity, width in WIDTHS.items():
        mine = [i for i in spans if i.vehicle == row and i.activity == activity]
        if not mine:
            continue
        inside = np.zeros(len(t), dtype=bool)
        for i in mine:
            inside |= (t >= i.start_s - 1e-9) & (t <= i.end_s + 1e-9)
        line = uplot.Series(
            label=f"{name} {activity}",
            stroke=_hex(vehicle_color(row)),
            width=width,
            points={"show": False},
        )
        if activity in DASHES:
            line["dash"] = DASHES[activity]
        found.append((np.where(inside, row + 1.0, np.nan), line))
    return found


def timeline_chart(sortie: schemas.Sortie) -> Chart:
    """The chart: t (s) across, a row per vehicle (one point at 0 s when nothing flew)."""
    spans = intervals(sortie)
    released = releases(sortie)
    ends = {t for i in spans for t in (i.start_s, i.end_s, (i.start_s + i.end_s) / 2)}
    t = np.array(sorted(ends | {when for when, _ in released}) or [0.0])
    data: list[np.ndarray] = [t]
    series: list[uplot.Series] = [uplot.Series(label="t (s)")]
    names = [v.name for v in sortie.request.vehicles]
    for row, name in enumerate(names):
        for column, line in _activity_series(t, spans, row, name):
            data.append(column)
            series.append(line)
    if released:
        column = np.full(len(t), np.nan)
        for when, row in released:
            column[np.searchsorted(t, when)] = row + 1.0
        data.append(column)
        series.append(
            uplot.Series(
                label="release",
                stroke="#2ca02c",
                width=0.0,
                points={"show": True, "size": 9.0, "space": 0.0, "fill": "#2ca02c"},
            )
        )
    title = "Timeline: rows " + ", ".join(f"{k + 1} {n}" for k, n in enumerate(names))
    return Chart("timeline", title, tuple(data), tuple(series), "vehicle")


def timeline_axes() -> tuple[uplot.Axis, ...]:
    """Time across in seconds; the rows' numbers up (the title names them)."""
    return (
        uplot.Axis(label="t (s)"),
        uplot.Axis(label="vehicle", incrs=(1.0,)),
    )


def timeline_scales(sortie: schemas.Sortie) -> dict[str, uplot.Scale]:
    """The rows with half a row above and below."""
    count = len(sortie.request.vehicles)
    return {"x": uplot.Scale(time=False), "y": uplot.Scale(auto=False, range=(0.5, count + 0.5))}
