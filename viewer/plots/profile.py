"""The terrain profile along a plan's path: the real ground under it, the clearance floor
(``h_min`` above that ground, eq. 18's constraint) and the path's height, against the
horizontal distance flown from the start; the approach is where the path comes down to
the target. A uPlot chart for the Plots tab (:class:`viewer.plots.charts.Chart`)."""

from __future__ import annotations

from viser import uplot

from viewer.geometry.site.profile import Profile
from viewer.plots.charts import Chart

GROUND_COLOR = "#8c6d31"
FLOOR_COLOR = "#e02020"
PATH_COLOR = "#1f77b4"


def profile_chart(profile: Profile, min_clearance_m: float) -> Chart:
    """Ground, floor and path heights (m above the target's ground) over distance (m); the
    title gives the least clearance over the DEM and where."""
    at_m, least_m = profile.least()
    floor = uplot.Series(
        label=f"ground + h_min {min_clearance_m:g} m", stroke=FLOOR_COLOR, width=1.5
    )
    floor["dash"] = (6.0, 4.0)
    series = (
        uplot.Series(label="s (m)"),
        uplot.Series(
            label="ground (m)", stroke=GROUND_COLOR, width=2.0, fill="rgba(140,109,49,0.25)"
        ),
        floor,
        uplot.Series(label="path (m)", stroke=PATH_COLOR, width=2.0),
    )
    data = (profile.distance_m, profile.ground_m, profile.floor_m, profile.path_m)
    title = f"Terrain profile: least clearance {least_m:.1f} m at {at_m:.0f} m"
    return Chart("profile", title, data, series, "m")


def profile_axes() -> tuple[uplot.Axis, ...]:
    return (uplot.Axis(label="s, horizontal from the start (m)"), uplot.Axis(label="height (m)"))
