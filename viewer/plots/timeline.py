"""A sortie's timeline as one uPlot chart: per vehicle a stepped line at its activity
(at base, refill, transit, drop), in its route's colour, and the releases as points.

Vehicle k's band holds four levels, ``4 k + (0 at base, 1 refill, 2 transit, 3 drop)``,
named on the y axis. The line steps at each event (docs/sorties.md, "Timeline"): the x
column holds every event's time and the same less :data:`STEP_S`, so the steps are
upright and every value is a number (viser sends typed arrays, in which uPlot sees no
gaps: a series cannot be left out between two intervals, so each vehicle is one line).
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
LEVELS = {"at base": 0, "refill": 1, "transit": 2, "drop": 3}
BAND = 4
STEP_S = 1e-3
RELEASE_COLOR = "#2ca02c"
"""Green, as the release in the plan's charts."""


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


def releases(sortie: schemas.Sortie) -> list[tuple[float, int]]:
    """(t_s, vehicle row) of every release."""
    names = [v.name for v in sortie.request.vehicles]
    return [
        (e.t_s, names.index(tl.vehicle))
        for tl in sortie.timeline
        for e in tl.events
        if e.event == "release"
    ]


def level_at(spans: list[Interval], row: int, t: np.ndarray) -> np.ndarray:
    """Vehicle ``row``'s level at times ``t``: its activity's, at base outside them (an
    interval holds its start, not its end)."""
    level = np.full(len(t), float(LEVELS["at base"]))
    for span in spans:
        if span.vehicle == row:
            inside = (t >= span.start_s) & (t < span.end_s)
            level[inside] = LEVELS[span.activity]
    return BAND * row + level


def _hex(color: tuple[int, int, int]) -> str:
    return "#{:02x}{:02x}{:02x}".format(*color)


def timeline_chart(sortie: schemas.Sortie) -> Chart:
    """The chart: t (s) across, a stepped line per vehicle, the releases as points."""
    spans = intervals(sortie)
    released = releases(sortie)
    events = {t for i in spans for t in (i.start_s, i.end_s)} | {w for w, _ in released}
    # Just before each event the level it leaves, at the event the one it enters.
    t = np.array(sorted(events | {e - STEP_S for e in events} | {0.0}))
    data: list[np.ndarray] = [t]
    series: list[uplot.Series] = [uplot.Series(label="t (s)")]
    names = [v.name for v in sortie.request.vehicles]
    for row, name in enumerate(names):
        data.append(level_at(spans, row, t))
        series.append(
            uplot.Series(
                label=name, stroke=_hex(vehicle_color(row)), width=3.0, points={"show": False}
            )
        )
    if released:
        column = np.full(len(t), np.nan)
        for when, row in released:
            column[np.searchsorted(t, when)] = BAND * row + LEVELS["drop"]
        data.append(column)
        series.append(
            uplot.Series(
                label="release",
                stroke="rgba(0,0,0,0)",
                points={
                    "show": True,
                    "size": 9.0,
                    "space": 0.0,
                    "stroke": RELEASE_COLOR,
                    "fill": RELEASE_COLOR,
                },
            )
        )
    title = "Timeline: each vehicle at base, refilling, in transit or dropping"
    return Chart("timeline", title, tuple(data), tuple(series), "activity")


def timeline_axes(sortie: schemas.Sortie) -> tuple[uplot.Axis, ...]:
    """Time across in seconds; up, each vehicle's four levels by name."""
    names = [v.name for v in sortie.request.vehicles]
    splits = [float(BAND * row + level) for row in range(len(names)) for level in LEVELS.values()]
    values = [f"{name} {what}" if what == "drop" else what for name in names for what in LEVELS]
    return (
        uplot.Axis(label="t (s)"),
        uplot.Axis(splits=tuple(splits), values=tuple(values), size=95.0),
    )


def timeline_scales(sortie: schemas.Sortie) -> dict[str, uplot.Scale]:
    """Every vehicle's band, with half a level above and below."""
    top = BAND * len(sortie.request.vehicles) - 1
    return {"x": uplot.Scale(time=False), "y": uplot.Scale(auto=False, range=(-0.5, top + 0.5))}
