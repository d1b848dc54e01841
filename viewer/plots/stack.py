"""A stack of uPlot charts in one GUI folder: drawn anew for each plan, a now line moved.

The Plots tab keeps its charts with a now line that follows the animation
(:meth:`ChartStack.move_now`); the Compare tab's A/B overlay has none.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence

import viser
from viser import uplot

from viewer.plots.charts import CHART_SCALES, Chart, with_now_line


class ChartStack:
    """The charts shown in ``folder``, one uPlot each, in order.

    ``sync_key``: the charts that share one hover cursor (those on one time axis).

    ``now_line``: each chart carries :func:`viewer.plots.charts.with_now_line`, and
    :meth:`move_now` moves it; only the data is sent then, not the chart.
    """

    def __init__(
        self,
        server: viser.ViserServer,
        folder: viser.GuiFolderHandle,
        sync_key: str,
        now_line: bool = False,
    ) -> None:
        self._server = server
        self._folder = folder
        self._sync_key = sync_key
        self._now_line = now_line
        self._lock = threading.Lock()
        # Held without their now line: each move rebuilds it from these.
        self._charts: list[Chart] = []
        self._handles: list[viser.GuiUplotHandle] = []
        self.now_s: float | None = None

    def show(
        self,
        charts: Sequence[Chart],
        titles: Sequence[str],
        axes: Sequence[tuple[uplot.Axis, ...]],
        now_s: float = 0.0,
    ) -> None:
        """Replace the charts; with a now line, it starts at ``now_s``.

        Charts of the same series as those shown are updated in place: a chart mounted
        anew in the browser is blank until its canvas is drawn (seconds on a software
        renderer), and a plan after a plan should not blank the tab."""
        with self._lock, self._server.atomic():
            self.now_s = now_s if self._now_line else None
            if self._same_series(charts):
                for k, (chart, handle) in enumerate(zip(charts, self._handles, strict=True)):
                    handle.title = titles[k]
                    handle.axes = axes[k]
                    handle.series = self._drawn(chart).series
                    handle.data = self._drawn(chart).data
                self._charts = list(charts)
                return
            self._remove()
            for order, chart in enumerate(charts):
                self._handles.append(self._add(chart, titles[order], axes[order], order))
                self._charts.append(chart)

    def _same_series(self, charts: Sequence[Chart]) -> bool:
        """Whether ``charts`` have the columns and series labels of those shown."""
        return len(charts) == len(self._charts) and all(
            [s.get("label") for s in new.series] == [s.get("label") for s in old.series]
            for new, old in zip(charts, self._charts, strict=True)
        )

    def _add(
        self, chart: Chart, title: str, axes: tuple[uplot.Axis, ...], order: int
    ) -> viser.GuiUplotHandle:
        drawn = self._drawn(chart)
        with self._folder:
            return self._server.gui.add_uplot(
                data=drawn.data,
                series=drawn.series,
                title=title,
                cursor={"sync": {"key": self._sync_key}},
                # Labels only: a live legend reads "--" until the cursor is on the chart.
                legend={"live": False},
                scales=CHART_SCALES,
                axes=axes,
                aspect=1.6,
                order=order,
            )

    def clear(self) -> None:
        with self._lock:
            self._remove()

    def move_now(self, t_s: float) -> None:
        """Move every chart's now line to ``t_s`` (nothing without a now line or charts)."""
        with self._lock:
            if not self._now_line or not self._charts:
                return
            self.now_s = t_s
            with self._server.atomic():
                for chart, handle in zip(self._charts, self._handles, strict=True):
                    handle.data = self._drawn(chart).data

    def drawn(self) -> list[Chart]:
        """The charts as the browser has them, now line included."""
        with self._lock:
            return [self._drawn(chart) for chart in self._charts]

    def _drawn(self, chart: Chart) -> Chart:
        if self.now_s is None:
            return chart
        return with_now_line(chart, self.now_s)

    def _remove(self) -> None:
        for handle in self._handles:
            handle.remove()
        self._handles, self._charts = [], []
