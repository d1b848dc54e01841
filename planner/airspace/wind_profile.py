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


def _smooth_floor(z: Any, floor: float) -> Any:
    """max(z, floor), rounded over about _SMOOTH_M: at least the floor, C-infinity."""
    if _is_symbol(z):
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
    lib = ca if _is_symbol(height_m) else np
    if isinstance(model, schemas.PowerLawProfile):
        z = _smooth_floor(height_m, FLOOR_M)
        return (z / model.reference_height_m) ** model.exponent
    if isinstance(model, schemas.LogLawProfile):
        z0 = model.roughness_length_m
        z = _smooth_floor(height_m, max(FLOOR_M, 1.5 * z0))
        return lib.log(z / z0) / np.log(model.reference_height_m / z0)
    raise ValueError("layers have no speed factor: use wind_at")


def wind_at(wind: schemas.Wind | Mapping[str, Any] | Any, height_m: Any) -> tuple[Any, Any]:
    """The wind velocity (east, north; m/s) at ``height_m`` above the ground (a number, an
    array or a CasADi symbol) for ``wind`` (``schemas.Wind``, the planner's ``Wind``, or
    their JSON)."""
    speed, bearing, profile = _fields(wind)
    model = _profile_model(profile)
    if isinstance(model, schemas.LayeredProfile):
        return _layers(model, height_m)
    east, north = unit_vector(bearing)
    factor = speed_factor(model, height_m)
    return (-speed * east * factor, -speed * north * factor)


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


def _layers(model: schemas.LayeredProfile, height_m: Any) -> tuple[Any, Any]:
    """The layers' wind vector at ``height_m``: the lowest layer's, plus each gap's change
    weighted by the smoothstep of the height's share of that gap."""
    lib = ca if _is_symbol(height_m) else np
    z = height_m if lib is ca else np.asarray(height_m, dtype=float)
    vectors = [
        tuple(-layer.speed_mps * c for c in unit_vector(layer.from_bearing_deg))
        for layer in model.layers
    ]
    east, north = vectors[0]
    for (low, high), (v0, v1) in zip(
        zip(model.layers[:-1], model.layers[1:], strict=True),
        zip(vectors[:-1], vectors[1:], strict=True),
        strict=True,
    ):
        weight = _smoothstep((z - low.height_m) / (high.height_m - low.height_m), lib)
        east = east + (v1[0] - v0[0]) * weight
        north = north + (v1[1] - v0[1]) * weight
    return east, north
