"""Which control sets which request field, and what differs between two requests, in words.

The service names a refused field by its request path (``payload.mass_kg``) and a
plan's reason names the option that made it infeasible the same way
(``safety.max_ground_contact_probability``); :func:`controls_of` turns those paths into
the controls to highlight. :func:`changed_paths` lists where two requests differ, and
:func:`change_words` says it short (``wind 4 m/s, slope 20 %``): the plan list's
labels and the stale summary's "changed since" both read it.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from typing import Any

import schemas

REQUEST_PATHS: dict[str, tuple[str, ...]] = {
    "plan_name": ("name",),
    "site_lat_deg": ("target",),
    "site_lon_deg": ("target",),
    "site_alt_m": ("target",),
    "target_east_m": ("target",),
    "target_north_m": ("target",),
    "geodetic": ("target",),
    "wind_speed_mps": ("environment.wind.speed_mps",),
    "wind_from_deg": ("environment.wind.from_bearing_deg",),
    "grade_percent": ("environment.terrain.grade_percent",),
    "uphill_deg": ("environment.terrain.uphill_bearing_deg",),
    "payload_kg": ("payload.mass_kg",),
    "release_model": ("payload.release.model", "payload.release"),
    "pump_flow_kg_per_s": ("payload.release.flow_kg_per_s",),
    "hole_area_m2": ("payload.release.hole_area_m2",),
    "base_area_m2": ("payload.release.base_area_m2",),
    "fluid_density_kg_per_m3": ("payload.release.fluid_density_kg_per_m3",),
    "aim": ("payload.release.aim",),
    "vehicle_mass_kg": ("vehicle.mass_kg",),
    "max_thrust_n": ("vehicle.max_thrust_n",),
    "usable_thrust_fraction": ("vehicle.usable_thrust_fraction",),
    "drag_k_kg_per_m": ("vehicle.drag_k_kg_per_m",),
    "pitch_gain_per_s": ("vehicle.pitch_gain_per_s",),
    "start_distance_m": ("start.distance_m",),
    "start_altitude_m": ("start.altitude_m",),
    "start_speed_mps": ("start.speed_mps",),
    "heading_rule": ("constraints.heading_deg", "constraints.heading_sector_deg"),
    "heading_deg": ("constraints.heading_deg",),
    "sector_min_deg": ("constraints.heading_sector_deg.min_deg",),
    "sector_max_deg": ("constraints.heading_sector_deg.max_deg",),
    "min_clearance_m": ("constraints.min_clearance_m",),
    "nodes_approach": ("nodes.approach",),
    "nodes_release": ("nodes.release",),
    "nodes_recovery": ("nodes.recovery",),
    "failsafe": ("safety.failsafe",),
    "risk_bounded": ("safety.max_ground_contact_probability",),
    "max_ground_contact_probability": ("safety.max_ground_contact_probability",),
    "risk_confidence": ("safety.confidence",),
    "fire_radius_auto": ("fire_zone.radius_m",),
    "fire_radius_m": ("fire_zone.radius_m",),
    "plume_height_m": ("fire_zone.plume_height_m",),
    "keep_out": ("fire_zone.keep_out",),
}
"""Each control and the request paths it sets (a refusal of any of them is the control's)."""

_ALL_PATHS = sorted({p for own in REQUEST_PATHS.values() for p in own}, key=len, reverse=True)
_PATH = re.compile(r"\b(?:" + "|".join(re.escape(p) for p in _ALL_PATHS) + r")\b")
"""A request path in words, the longest first (``payload.release.model`` before ``payload``)."""


def controls_of(paths: Iterable[str]) -> set[str]:
    """The controls that set any of ``paths`` (a path and any path inside it; an export's
    ``request.`` prefix is the request's own)."""
    paths = [p.removeprefix("request.") for p in paths]
    return {
        control
        for control, own in REQUEST_PATHS.items()
        for path in paths
        for mine in own
        if path == mine or path.startswith(mine + ".") or mine.startswith(path + ".")
    }


def paths_named(text: str) -> list[str]:
    """The request paths a refusal's words name, in order (each once)."""
    return list(dict.fromkeys(match.group(0) for match in _PATH.finditer(text)))


def _leaves(value: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(value, dict):
        out: dict[str, Any] = {}
        for key, inner in value.items():
            out.update(_leaves(inner, f"{prefix}.{key}" if prefix else key))
        return out
    return {prefix: value}


IGNORED = ("name",)
"""Request paths that do not change the drop (a plan's name)."""


def changed_paths(before: schemas.PlanRequest, after: schemas.PlanRequest) -> list[str]:
    """The leaf paths whose value differs between two requests, in request order."""
    a, b = _leaves(before.model_dump(mode="json")), _leaves(after.model_dump(mode="json"))
    keys = list(b) + [k for k in a if k not in b]
    return [k for k in keys if a.get(k) != b.get(k) and not k.startswith(IGNORED)]


def _number(value: Any) -> str:
    return (
        f"{value:g}"
        if isinstance(value, float | int) and not isinstance(value, bool)
        else (str(value))
    )


WORDS: dict[str, str] = {
    "environment.wind.speed_mps": "wind {} m/s",
    "environment.wind.from_bearing_deg": "wind from {}°",
    "environment.terrain.grade_percent": "slope {} %",
    "environment.terrain.uphill_bearing_deg": "uphill {}°",
    "payload.mass_kg": "payload {} kg",
    "payload.release.model": "{} release",
    "payload.release.flow_kg_per_s": "flow {} kg/s",
    "payload.release.aim": "aim {}",
    "start.distance_m": "start {} m out",
    "start.altitude_m": "start {} m up",
    "start.speed_mps": "start {} m/s",
    "constraints.min_clearance_m": "h_min {} m",
    "constraints.heading_deg": "heading {}°",
    "safety.failsafe": "failsafe {}",
    "safety.max_ground_contact_probability": "P(contact) ≤ {}",
    "safety.confidence": "confidence {}",
    "fire_zone.radius_m": "zone {} m",
    "fire_zone.plume_height_m": "plume {} m",
    "fire_zone.keep_out": "keep-out {}",
    "vehicle.mass_kg": "m_UAV {} kg",
    "vehicle.max_thrust_n": "thrust {} N",
    "vehicle.drag_k_kg_per_m": "k {} kg/m",
    "vehicle.pitch_gain_per_s": "K_theta {} 1/s",
}
"""How a changed path reads, its value in the braces."""
NONE_WORDS = {
    "constraints.heading_deg": "free heading",
    "safety.max_ground_contact_probability": "no risk bound",
    "fire_zone.radius_m": "zone from footprint",
    "constraints.heading_sector_deg": "no sector",
    "target": "no target",
}
"""How a path reads when its value is null."""


VALUE_WORDS: dict[tuple[str, Any], str] = {
    ("safety.failsafe", "stuck_payload"): "failsafe on",
    ("safety.failsafe", "none"): "failsafe off",
    ("fire_zone.keep_out", True): "keep-out on",
    ("fire_zone.keep_out", False): "keep-out off",
}
"""How a path reads at a value that has words of its own."""


def path_words(path: str, value: Any) -> str:
    """One changed path in a few words, e.g. ``slope 20 %`` or ``failsafe on``."""
    if (path, value) in VALUE_WORDS:
        return VALUE_WORDS[(path, value)]
    if value is None:
        return NONE_WORDS.get(path, f"no {path.rsplit('.', 1)[-1]}")
    if path in WORDS:
        return WORDS[path].format(_number(value))
    return f"{path.rsplit('.', 1)[-1].replace('_', ' ')} {_number(value)}"


def change_words(before: schemas.PlanRequest, after: schemas.PlanRequest, most: int = 4) -> str:
    """Where ``after`` differs from ``before``, short: ``wind 4 m/s, slope 20 %`` (at most
    ``most`` changes, then how many more); ``same inputs`` when nothing differs."""
    values = _leaves(after.model_dump(mode="json"))
    paths = changed_paths(before, after)
    if "payload.release.model" in paths:
        # Another release model: its parameters come with it, unsaid.
        paths = [p for p in paths if not p.startswith("payload.release.") or p.endswith(".model")]
    wind = ("environment.wind.speed_mps", "environment.wind.from_bearing_deg")
    phrases = {p: path_words(p, values.get(p)) for p in paths}
    if all(p in phrases for p in wind):
        phrases[wind[0]] = f"wind {_number(values[wind[0]])} m/s from {_number(values[wind[1]])}°"
        del phrases[wind[1]]
    words = list(dict.fromkeys(phrases.values()))
    if not words:
        return "same inputs"
    shown = ", ".join(words[:most])
    return shown if len(words) <= most else f"{shown} and {len(words) - most} more"


NAMES: dict[str, str] = {
    "environment.wind.speed_mps": "wind speed",
    "environment.wind.from_bearing_deg": "wind bearing",
    "environment.terrain.grade_percent": "slope",
    "environment.terrain.uphill_bearing_deg": "uphill bearing",
    "payload.mass_kg": "payload",
    "payload.release.model": "release model",
    "constraints.min_clearance_m": "h_min",
    "constraints.heading_deg": "heading",
    "constraints.heading_sector_deg": "heading sector",
    "safety.max_ground_contact_probability": "risk bound",
    "vehicle.mass_kg": "m_UAV",
}
"""A changed path's name, without its value (a path not here: its last part in words)."""


def change_names(before: schemas.PlanRequest, after: schemas.PlanRequest) -> str:
    """Which inputs differ, by name only (``wind speed, slope``): the same words while a
    slider moves on, so what shows them need not be sent again at every step."""
    paths = changed_paths(before, after)
    if "payload.release.model" in paths:  # another model: its parameters come with it
        paths = [p for p in paths if not p.startswith("payload.release.") or p in NAMES]
    names = [NAMES.get(path) or _last_words(path) for path in paths]
    return ", ".join(dict.fromkeys(names)) or "nothing"


def _last_words(path: str) -> str:
    """``start.distance_m`` as ``start distance``: the path's last two parts, no unit."""
    parts = path.split(".")[-2:]
    last = parts[-1]
    for unit in ("_mps", "_deg", "_kg", "_m", "_s", "_n", "_percent"):
        last = last.removesuffix(unit)
    words = [parts[0], last] if len(parts) == 2 and parts[0] in ("start", "nodes") else [last]
    return " ".join(words).replace("_", " ")


def first_words(request: schemas.PlanRequest) -> str:
    """The first plan's label: the inputs an operator changes most, its release, payload,
    wind and slope (``immediate, 0.85 kg, wind 3 m/s from 135°, slope 0 %``)."""
    wind, terrain = request.environment.wind, request.environment.terrain
    return (
        f"{request.payload.release.model}, {request.payload.mass_kg:g} kg, wind "
        f"{wind.speed_mps:g} m/s from {wind.from_bearing_deg:g}°, slope {terrain.grade_percent:g} %"
    )
