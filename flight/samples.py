"""A stored plan on a fixed time grid, and what every export of it shares.

:func:`resample` interpolates a plan's own trajectory (``schemas.Plan`` dumped)
onto the requested dt; the helpers convert headings to PX4's and MRS's yaw,
positions to WGS84 (pymap3d, about the request's target; heights above
the ellipsoid and, with :mod:`planner.terrain.geoid`, above mean sea level), and rows to CSV.
The exports (:mod:`flight.exports`) and the flight stacks
(:mod:`flight.stacks`, :mod:`flight.missions`) build on this module and nothing here imports them.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

MIN_DT_S = 1e-3
"""The finest export interval: 1 kHz, faster than any autopilot takes setpoints."""


class ExportError(ValueError):
    """An export that cannot be made from this plan: the field (``loc``), what to change
    (``message``), the value given and the limit it broke."""

    def __init__(self, loc: str, message: str, value: Any = None, limit: Any = None) -> None:
        super().__init__(f"{loc}: {message}")
        self.loc, self.message, self.value, self.limit = loc, message, value, limit


@dataclass(frozen=True)
class Samples:
    """The trajectory on a fixed time grid, ENU about the target."""

    t_s: np.ndarray
    stage: list[str]
    position_m: np.ndarray  # (n, 3)
    velocity_mps: np.ndarray  # (n, 3)
    pitch_rad: np.ndarray
    pitch_ref_rad: np.ndarray
    thrust_n: np.ndarray
    mass_kg: np.ndarray
    release_index: int | None
    end_of_flow_index: int | None = None  # Gradual release only (flight/events).

    def __len__(self) -> int:
        return len(self.t_s)


TAILS = ("exact", "extrapolate")


def resample(
    plan: dict[str, Any], dt: float, max_samples: int = 200_000, tail: str = "exact"
) -> Samples:
    """Interpolate the plan's trajectory onto ``t0, t0 + dt, ...`` up to its end.

    Where two source samples share a time (a stage boundary, the mass step of
    an immediate release), the later one wins, so the grid sees the state
    after the event. When ``dt`` does not divide the plan's duration the grid
    stops short of its end; ``tail`` keeps the plan's last state: ``exact`` adds
    a row at the plan's own end (for formats with a time column), ``extrapolate``
    one more grid row past it, the last state moved on at its velocity (for
    fixed-dt formats such as the MRS loader's).
    """
    source = plan.get("trajectory") or []
    if not source:
        raise ExportError(
            "trajectory",
            f"plan is {plan.get('status')}: it has no trajectory to export",
        )
    if not (isinstance(dt, int | float) and math.isfinite(dt) and dt > 0):
        raise ExportError("dt", "must be a positive number of seconds", dt)
    t_src = np.array([s["t_s"] for s in source], dtype=float)
    keep = np.append(np.diff(t_src) > 0, True)  # The last of each run of equal times.
    src = [s for s, k in zip(source, keep, strict=True) if k]
    t_src = t_src[keep]
    t0, t_end = float(t_src[0]), float(t_src[-1])
    # In floats first: a tiny dt makes a step count no integer can hold.
    steps = (t_end - t0) / dt + 1e-9
    if not math.isfinite(steps) or math.floor(steps) + 1 > max_samples:
        raise ExportError(
            "dt",
            f"{dt:g} s over {t_end - t0:.2f} s makes {steps + 1:.3g} samples; at most "
            f"{max_samples} are exported (FIREDROP_MAX_EXPORT_SAMPLES): give a larger dt",
            dt,
            (t_end - t0) / max_samples,
        )
    count = math.floor(steps) + 1
    t = t0 + dt * np.arange(count)
    short = t[-1] < t_end - 1e-9
    if short and tail == "exact":
        t = np.append(t, t_end)
    elif short and tail == "extrapolate":
        t = np.append(t, t0 + dt * count)

    def column(key: str) -> np.ndarray:
        return np.interp(t, t_src, np.array([s[key] for s in src], dtype=float))

    def vector(key: str) -> np.ndarray:
        values = np.array([s[key] for s in src], dtype=float)
        out = np.column_stack([np.interp(t, t_src, values[:, i]) for i in range(3)])
        if key == "position_m":
            beyond = np.clip(t - t_end, 0.0, None)[:, None]
            out = out + beyond * np.asarray(src[-1]["velocity_mps"], dtype=float)
        return out

    index = np.clip(np.searchsorted(t_src, t + 1e-12, side="right") - 1, 0, len(src) - 1)
    release = plan.get("release") or {}
    release_index = None
    if "time_s" in release:
        after = np.nonzero(t >= float(release["time_s"]) - 1e-9)[0]
        release_index = int(after[0]) if len(after) else None
    return Samples(
        t_s=t,
        stage=[src[i]["stage"] for i in index],
        position_m=vector("position_m"),
        velocity_mps=vector("velocity_mps"),
        pitch_rad=column("pitch_rad"),
        pitch_ref_rad=column("pitch_ref_rad"),
        thrust_n=column("thrust_n"),
        mass_kg=column("mass_kg"),
        release_index=release_index,
    )


def wrap_pi(angle: float) -> float:
    """The same angle in (-pi, pi]."""
    wrapped = math.remainder(angle, 2 * math.pi)
    return math.pi if wrapped == -math.pi else wrapped


def px4_yaw_rad(bearing_deg: float) -> float:
    """PX4 yaw: the compass bearing in radians (NED, clockwise from north)."""
    return wrap_pi(math.radians(bearing_deg))


def mrs_heading_rad(bearing_deg: float) -> float:
    """MRS heading: yaw in the ENU world frame, counter-clockwise from east (pi/2 - bearing)."""
    return wrap_pi(math.pi / 2 - math.radians(bearing_deg))


def target_of(plan: dict[str, Any]) -> dict[str, float] | None:
    return (plan.get("request") or {}).get("target")


ALT_DATUMS = ("ellipsoid", "amsl")
"""What a request's ``target.alt_m`` is measured from: the WGS84 ellipsoid or mean sea level."""


@dataclass(frozen=True)
class GeodeticPoints:
    """WGS84 positions with their heights in every datum this server can give.

    ``alt_ellipsoid_m`` is the WGS84 ellipsoidal height, ``alt_amsl_m`` the
    height above the EGM96 geoid (:mod:`planner.terrain.geoid`). Both are there when
    the geoid grid is installed; without it only the request's own datum is.
    """

    lat_deg: np.ndarray
    lon_deg: np.ndarray
    alt_ellipsoid_m: np.ndarray | None
    alt_amsl_m: np.ndarray | None

    def __len__(self) -> int:
        return len(self.lat_deg)

    @property
    def columns(self) -> list[str]:
        """The CSV columns, each height named by its datum."""
        names = ["lat_deg", "lon_deg"]
        if self.alt_ellipsoid_m is not None:
            names.append("alt_ellipsoid_m")
        if self.alt_amsl_m is not None:
            names.append("alt_amsl_m")
        return names

    def row(self, i: int) -> list[float]:
        values = [rounded(self.lat_deg[i], 9), rounded(self.lon_deg[i], 9)]
        for alt in (self.alt_ellipsoid_m, self.alt_amsl_m):
            if alt is not None:
                values.append(rounded(alt[i], 4))
        return values

    def describe(self) -> str:
        """The datums in words, for a file's header or a JSON key."""
        parts = []
        if self.alt_ellipsoid_m is not None:
            parts.append("alt_ellipsoid_m above the WGS84 ellipsoid")
        if self.alt_amsl_m is not None:
            parts.append("alt_amsl_m above mean sea level (EGM96 geoid)")
        return "WGS84 lat_deg, lon_deg; " + ", ".join(parts)


def target_datum(target: dict[str, Any]) -> str:
    datum = target.get("alt_datum", "ellipsoid")
    if datum not in ALT_DATUMS:
        raise ExportError(
            "request.target.alt_datum", f"must be one of {', '.join(ALT_DATUMS)}", datum
        )
    return str(datum)


def geodetic_points(plan: dict[str, Any], enu_m: np.ndarray) -> GeodeticPoints | None:
    """WGS84 positions of ENU points about the target (None without a target).

    pymap3d works on the ellipsoid, so a target given above mean sea level
    is first raised by the geoid undulation there. Without the geoid grid the
    heights stay in the request's datum: the local vertical of the plan's few
    hundred metres is the same for both to well under a centimetre.
    """
    target = target_of(plan)
    if target is None:
        return None
    import pymap3d

    from planner.terrain import geoid

    datum = target_datum(target)
    lat0, lon0 = float(target["lat_deg"]), float(target["lon_deg"])
    alt0 = float(target.get("alt_m", 0.0))
    has_geoid = geoid.available()
    if datum == "amsl" and has_geoid:
        alt0 = float(geoid.ellipsoidal_m(lat0, lon0, alt0)[0])
    enu = np.atleast_2d(np.asarray(enu_m, dtype=float))
    lat, lon, alt = pymap3d.enu2geodetic(enu[:, 0], enu[:, 1], enu[:, 2], lat0, lon0, alt0)
    lat, lon, alt = (np.atleast_1d(np.asarray(a, dtype=float)) for a in (lat, lon, alt))
    if has_geoid:
        return GeodeticPoints(lat, lon, alt, geoid.amsl_m(lat, lon, alt))
    if datum == "amsl":
        return GeodeticPoints(lat, lon, None, alt)
    return GeodeticPoints(lat, lon, alt, None)


def plan_heading(plan: dict[str, Any]) -> float:
    heading = plan.get("heading_deg")
    if heading is None:
        raise ExportError("heading_deg", f"plan is {plan.get('status')}: it has no heading")
    return float(heading)


def rounded(value: float, digits: int = 6) -> float:
    return round(float(value), digits)


def csv_text(header: list[str], rows: list[list[Any]], with_header: bool = True) -> str:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    if with_header:
        writer.writerow(header)
    writer.writerows(rows)
    return out.getvalue()
