"""A wind that changes with height above the ground, on numbers and on CasADi symbols.

:func:`wind_at` gives the horizontal wind velocity (east, north; m/s, the
vector that blows, ``-speed (sin b, cos b)`` for a wind from bearing b) at a
height above the ground, for the request's ``environment.wind``:

- no profile: today's uniform wind, whatever the height;
- ``power_law``: ``u(z) = u_ref (z / z_ref)^alpha``;
- ``log_law``: ``u(z) = u_ref ln(z / z0) / ln(z_ref / z0)``;
- ``layers``: measured (height, speed, bearing) layers; between two layers
  each component of the vector moves from one to the other along a
  smoothstep (``3 s^2 - 2 s^3`` of the height's share ``s`` of the gap):
  exact at every layer, monotone between them, with a continuous
  derivative; below the lowest layer and above the highest it is that
  layer's.

The laws go to zero at the ground, where neither holds (and the power law's
derivative is infinite): below :data:`FLOOR_M` (and, for the log law, 1.5
z0) the height is held at that floor through a smooth maximum, so a
solver's derivatives stay finite (it moves a height of z metres by
0.0025/z m, a relative 1e-5 of the speed at 10 m). The direction of a law's wind is the
request's ``from_bearing_deg`` at every height.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import casadi as ca
import numpy as np

import schemas
from planner.model.environment import unit_vector

FLOOR_M = 0.5
"""The height below which a law's wind is held (m above ground)."""
_SMOOTH_M = 0.1  # the smooth maximum's rounding at the floor, m


def _is_symbol(value: Any) -> bool:
    return isinstance(value, ca.SX | ca.MX)


def _smooth_floor(z: Any, floor: Any) -> Any:
    """max(z, floor), rounded over about _SMOOTH_M: at least the floor, C-infinity."""
    if _is_symbol(z) or _is_symbol(floor):
        return 0.5 * (z + floor + ca.sqrt((z - floor) ** 2 + _SMOOTH_M**2))
    z = np.asarray(z, dtype=float)
    return 0.5 * (z + floor + np.sqrt((z - floor) ** 2 + _SMOOTH_M**2))


def _profile_model(profile: Any) -> Any:
    if profile is None or isinstance(profile, schemas.PowerLawProfile | schemas.LogLawProfile):
        return profile
    if isinstance(profile, schemas.LayeredProfile):
        return profile
    return schemas.Wind.model_validate({"profile": profile}).profile


def speed_factor(profile: Any, height_m: Any) -> Any:
    """u(z) / u_ref of a power or log law (1 without a profile): numbers or symbols."""
    model = _profile_model(profile)
    if model is None:
        return 1.0
    if isinstance(model, schemas.LayeredProfile):
        raise ValueError("layers have no speed factor: use wind_at")
    return law_factor(profile_kind(model), profile_values(model), height_m)


def wind_at(wind: schemas.Wind | Mapping[str, Any] | Any, height_m: Any) -> tuple[Any, Any]:
    """The wind velocity (east, north; m/s) at ``height_m`` above the ground (a number, an
    array or a CasADi symbol) for ``wind`` (``schemas.Wind``, the planner's ``Wind``, or
    their JSON)."""
    speed, bearing, profile = _fields(wind)
    model = _profile_model(profile)
    east, north = unit_vector(bearing)
    reference = (-speed * east, -speed * north)
    if model is None:
        return reference
    return profile_wind(profile_kind(model), profile_values(model), reference, height_m)


def profile_kind(profile: Any) -> str:
    """The profile's model as a problem-shape choice: ``""`` (none), ``power_law``,
    ``log_law`` or ``layers<K>`` (K layers): a compiled problem is built per kind, its
    numbers (:func:`profile_values`) are parameters."""
    model = _profile_model(profile)
    if model is None:
        return ""
    if isinstance(model, schemas.LayeredProfile):
        return f"layers{len(model.layers)}"
    return str(model.model)


def profile_size(kind: str) -> int:
    """How many numbers :func:`profile_values` gives for ``kind``."""
    if not kind:
        return 0
    if kind.startswith("layers"):
        return 3 * int(kind.removeprefix("layers"))
    return 2


def profile_values(profile: Any) -> tuple[float, ...]:
    """The profile's numbers: a law's (z_ref, alpha) or (z_ref, z0); layers' heights, then
    their wind vectors' east and north components (m/s)."""
    model = _profile_model(profile)
    if model is None:
        return ()
    if isinstance(model, schemas.PowerLawProfile):
        return (model.reference_height_m, model.exponent)
    if isinstance(model, schemas.LogLawProfile):
        return (model.reference_height_m, model.roughness_length_m)
    vectors = [unit_vector(layer.from_bearing_deg) for layer in model.layers]
    return (
        *(layer.height_m for layer in model.layers),
        *(-layer.speed_mps * v[0] for layer, v in zip(model.layers, vectors, strict=True)),
        *(-layer.speed_mps * v[1] for layer, v in zip(model.layers, vectors, strict=True)),
    )


def profile_wind(kind: str, values: Any, reference: tuple[Any, Any], height_m: Any):
    """The wind (east, north) at ``height_m`` of a profile of ``kind`` with its numbers
    ``values`` (:func:`profile_values`; numbers or symbols, as the height) and the
    reference wind vector ``reference`` (a law's wind at z_ref; unused by layers)."""
    if not kind:
        return reference
    if kind.startswith("layers"):
        count = len(values) // 3
        heights = [values[i] for i in range(count)]
        vectors = [(values[count + i], values[2 * count + i]) for i in range(count)]
        return _layers(heights, vectors, height_m)
    factor = law_factor(kind, values, height_m)
    return (reference[0] * factor, reference[1] * factor)


def law_factor(kind: str, values: Any, height_m: Any) -> Any:
    """u(z) / u_ref of the power law (``values`` z_ref, alpha) or the log law (z_ref, z0)."""
    symbolic = _is_symbol(height_m) or any(_is_symbol(values[i]) for i in range(2))
    lib = ca if symbolic else np
    z_ref, shape = values[0], values[1]
    if kind == "power_law":
        z = _smooth_floor(height_m, FLOOR_M)
        return (z / z_ref) ** shape
    if kind == "log_law":
        floor = ca.fmax(FLOOR_M, 1.5 * shape) if symbolic else max(FLOOR_M, 1.5 * shape)
        z = _smooth_floor(height_m, floor)
        return lib.log(z / shape) / lib.log(z_ref / shape)
    raise ValueError(f"unknown wind profile {kind!r}")


def _fields(wind: Any) -> tuple[float, float, Any]:
    if isinstance(wind, Mapping):
        return (
            float(wind.get("speed_mps", 0.0)),
            float(wind.get("from_bearing_deg", 0.0)),
            (wind.get("profile")),
        )
    return float(wind.speed_mps), float(wind.from_bearing_deg), getattr(wind, "profile", None)


def _smoothstep(s: Any, lib: Any) -> Any:
    s = lib.fmin(lib.fmax(s, 0.0), 1.0) if lib is ca else np.clip(s, 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s)


def _layers(heights: list, vectors: list, height_m: Any) -> tuple[Any, Any]:
    """The layers' wind vector at ``height_m``: the lowest layer's, plus each gap's change
    weighted by the smoothstep of the height's share of that gap."""
    symbolic = _is_symbol(height_m) or any(_is_symbol(h) for h in heights)
    lib = ca if symbolic else np
    z = height_m if symbolic else np.asarray(height_m, dtype=float)
    east, north = vectors[0]
    for i in range(len(heights) - 1):
        (e0, n0), (e1, n1) = vectors[i], vectors[i + 1]
        weight = _smoothstep((z - heights[i]) / (heights[i + 1] - heights[i]), lib)
        east = east + (e1 - e0) * weight
        north = north + (n1 - n0) * weight
    return east, north
