"""The OCP's parameters p, declared once: every scenario value a compiled problem reads.

A problem is built once per :class:`~planner.ocp.layout.ProblemShape` and
serves any scenario of that shape, so every scenario value is a parameter of
the NLP. :class:`OcpParameters` names them, in the order of the vector p;
the same class holds plain numbers (one scenario, packed into p by
:meth:`OcpParameters.pack`) or CasADi symbols (the problem's own p, unpacked
by :meth:`OcpParameters.symbols`), so the equations read ``par.m_pyld`` in
both and a misspelt name fails where it is written.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from typing import Any, Generic, TypeVar

import numpy as np

from planner.airspace.corridor import AirspaceParameters
from planner.airspace.wind_profile import profile_size
from planner.ocp.layout import ProblemShape
from planner.terrain.spline import ProfileParameters

T = TypeVar("T")


@dataclass(frozen=True)
class OcpParameters(Generic[T]):
    """The parameters of eqs. 12-18, in the order of the vector p.

    The release model's own parameters (its ``parameters``, e.g. the pump's
    ``flow``) follow the base ones in p and are held by name in ``release``.
    """

    m_uav: T
    """kg: the vehicle without payload (m_UAV)."""
    m_pyld: T
    """kg: the payload at the start (m_pyld)."""
    f_usable: T
    """N: the usable share of the motors' thrust (f_max)."""
    k_drag: T
    """kg/m: the lumped drag rho C_D A of eq. 13."""
    k_theta: T
    """1/s: the pitch loop's gain K_theta of eq. 6."""
    wind_e: T
    wind_n: T
    """m/s: the wind's velocity, east and north."""
    grad_e: T
    grad_n: T
    """The terrain plane's gradient r, east and north (eq. 18)."""
    px0: T
    vx0: T
    pz0: T
    vz0: T
    theta0: T
    """The start state X(0) in the plane T (m, m/s, m, m/s, rad)."""
    theta0_is_equilibrium: T
    """1: start at the pitch that holds vx0 (trim), 0: at theta0."""
    h_min: T
    """m: the minimum clearance of eq. 18."""
    w_t: T
    w_pz: T
    w_vx: T
    """The weights of eq. 15."""
    aim_centroid: T
    """1: G aims the parcels' centroid, 0: the first parcel."""
    heading_e: T
    heading_n: T
    """x_T of a fixed heading (a free heading's is a decision variable)."""
    window_a_e: T
    window_a_n: T
    window_b_e: T
    window_b_n: T
    """The normals of a free heading's window (n . x_T >= 0 for both)."""
    zone_radius: T
    plume_height: T
    """m: the fire zone's cylinder (the keep-out's)."""
    f_min: T
    """N: the least total thrust (the flight stack's floor, a share of the motors' maximum)."""
    pitch_rate_max: T
    """rad/s: the largest |K_theta (theta_ref - theta)| of eq. 6 the attitude loop allows."""
    drag_vector: T
    """The drag model: 0 eq. 13 per axis, 1 eq. 2's vector form k |v - w| (v - w)."""
    release: Mapping[str, T] = field(default_factory=dict)
    """The release model's own parameters by name, in its ``parameters`` order."""
    terrain: ProfileParameters[T] | None = None
    """A DEM's ground along the fixed heading (``ProblemShape.terrain_samples``), last in
    p: its origin, step and coefficients; None on the plane."""
    airspace: AirspaceParameters[T] | None = None
    """The obstacles along the fixed heading (``ProblemShape.obstacle_polygons`` and
    ``obstacle_segments``), after the terrain in p; None without them."""
    wind_profile: tuple[T, ...] = ()
    """The wind profile's numbers (``ProblemShape.wind_profile``; planner.airspace.wind_profile
    ``profile_values``), after the obstacles': a law's z_ref and exponent or roughness, or the
    layers' heights and vectors; (wind_e, wind_n) is then a law's wind at z_ref."""

    @staticmethod
    def names(shape: ProblemShape) -> tuple[str, ...]:
        """The names of p's entries for ``shape``, in order: the base ones, the release
        model's own."""
        terrain = tuple(f"terrain_{i}" for i in range(_terrain_size(shape)))
        airspace = tuple(f"airspace_{i}" for i in range(_airspace_size(shape)))
        wind = tuple(f"wind_profile_{i}" for i in range(profile_size(shape.wind_profile)))
        return BASE_PARAMETERS + shape.release_class.parameters + terrain + airspace + wind

    @classmethod
    def symbols(cls, p: Any, shape: ProblemShape) -> OcpParameters[Any]:
        """The entries of the symbolic vector ``p`` of a problem of ``shape``, by name."""
        base = {name: p[i] for i, name in enumerate(BASE_PARAMETERS)}
        own = shape.release_class.parameters
        release = {name: p[len(BASE_PARAMETERS) + i] for i, name in enumerate(own)}
        terrain = airspace = None
        start = len(BASE_PARAMETERS) + len(own)
        if shape.terrain_samples:
            terrain = ProfileParameters.symbols(p[start:], shape.terrain_samples)
        start += _terrain_size(shape)
        if _airspace_size(shape):
            airspace = AirspaceParameters.symbols(
                p[start:], shape.obstacle_polygons, shape.obstacle_segments
            )
        start += _airspace_size(shape)
        wind = tuple(p[start + i] for i in range(profile_size(shape.wind_profile)))
        return cls(**base, release=release, terrain=terrain, airspace=airspace, wind_profile=wind)

    def pack(self, shape: ProblemShape) -> np.ndarray:
        """The vector p of ``shape`` (the release model's parameters must be its own)."""
        own = shape.release_class.parameters
        if set(self.release) != set(own):
            raise KeyError(
                f"release parameters {sorted(self.release)} are not the "
                f"{shape.release_model} model's {sorted(own)}"
            )
        base = [float(getattr(self, name)) for name in BASE_PARAMETERS]
        own_values = [float(self.release[name]) for name in own]  # type: ignore[arg-type]
        p: np.ndarray = np.array(base + own_values)
        if len(self.wind_profile) != profile_size(shape.wind_profile):
            raise KeyError(
                f"a problem of shape {shape.key} needs {profile_size(shape.wind_profile)} "
                f"wind profile numbers, not {len(self.wind_profile)}"
            )
        wind = np.array([float(v) for v in self.wind_profile])  # type: ignore[arg-type]
        if shape.terrain_samples:
            if self.terrain is None or self.terrain.samples != shape.terrain_samples:
                raise KeyError(
                    f"a problem of shape {shape.key} needs a ground profile of "
                    f"{shape.terrain_samples} samples"
                )
            p = np.concatenate((p, self.terrain.pack()))
        if _airspace_size(shape):
            air = self.airspace
            counts = (shape.obstacle_polygons, shape.obstacle_segments)
            if air is None or (len(air.profiles), len(air.segments)) != counts:
                raise KeyError(f"a problem of shape {shape.key} needs {counts} obstacles")
            p = np.concatenate((p, air.pack()))
        return np.concatenate((p, wind))

    def named(self) -> dict[str, T]:
        """Every value by its name in p, flat (the release model's among them)."""
        base = {name: getattr(self, name) for name in BASE_PARAMETERS}
        return {**base, **self.release}

    def with_start(self: OcpParameters[float], state: tuple[float, ...]) -> OcpParameters[float]:
        """The same scenario from a measured start state (p_x, v_x, p_z, v_z, theta)."""
        px, vx, pz, vz, theta = state
        return replace(
            self, px0=px, vx0=vx, pz0=pz, vz0=vz, theta0=theta, theta0_is_equilibrium=0.0
        )


BASE_PARAMETERS = tuple(
    f.name
    for f in fields(OcpParameters)
    if f.name not in ("release", "terrain", "airspace", "wind_profile")
)
"""The names of the parameters every problem has, in the order of p."""


def _terrain_size(shape: ProblemShape) -> int:
    return ProfileParameters.size(shape.terrain_samples) if shape.terrain_samples else 0


def _airspace_size(shape: ProblemShape) -> int:
    if not (shape.obstacle_polygons or shape.obstacle_segments):
        return 0
    return AirspaceParameters.size(shape.obstacle_polygons, shape.obstacle_segments)
